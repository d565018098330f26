# Procedural sprite video (dlam.data.synthetic) rendered at model_size.image_size; no files needed.
source: synthetic
video: sprites           # sprites | translation (a camera panning over a texture)
num_episodes: 128
episode_length: 48
gap: 4
sprite_size: null        # sprites only; null: image_size // 5
num_distractors: 0       # sprites only
max_speed: 2.0
textured_background: true  # sprites only
seed: 0                  # the video; trainer.seed drives the triplet draws
