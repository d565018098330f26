# Latent labels: python -m dlam.recipes.label checkpoint=<pretraining run> data_path=<dataset>
# Writes <data_path>.latents (or labels_path): per view, mu(T -> T+gap) for every frame T, the
# views' latent statistics (stats.safetensors, the policy's normalisation) and the encoder's
# informativeness on a seeded subset of the labelled pairs (printed, and in labels.json).
defaults:
  - override hydra/job_logging: disabled
  - _self_

checkpoint: ???
data_path: ???
labels_path: null  # null: <data_path>.latents (train_policy's labels_path default)
views: null        # null: every camera of the dataset
gap: 1             # frames from source to target; 1 is the paper's Eq. 14, others are recorded
                   # as a departure (e.g. gap=10, the encoders' training and evaluation gap)
informativeness:
  num_pairs: 256   # full-gap pairs decoded with true z / z = 0 / another pair's z; 0 skips
  seed: 0
batch_size: 64
device: cpu
precision: auto    # auto (bf16 autocast where native, else fp32) | bf16 | fp32: encoder passes
num_threads: null
overwrite: false
progress: true

hydra:
  job_logging:
    disable_existing_loggers: false   # quiet, without silencing the process's loggers
  output_subdir: null
  run:
    dir: .
  job:
    chdir: false
