# Evaluate one pretrained transition model on held-out windows (paper §4.2 + informativeness).
#   python -m dlam.recipes.evaluate checkpoint=runs/pretrain/dlam-seed0 data_path=data/mt50 output_dir=eval/dlam
#   python -m dlam.recipes.evaluate checkpoint=runs/pretrain/dlam-seed0 synthetic=true output_dir=eval/dlam_sprites
#   python -m dlam.recipes.evaluate checkpoint=untrained:dlam synthetic=true \
#       untrained.model.image_size=32 num_windows=16      # smoke run, random weights
defaults:
  - model_size@untrained.model: cpu   # network sizes for checkpoint=untrained:<variant> only
  - _self_

checkpoint: ???          # what dlam.training.load_pretrained opens, or "untrained:<variant>"
name: null               # label in tables and plots; defaults to the checkpoint's folder name
output_dir: outputs/evaluate
plots: true              # PNG figures (report.md shows them); false: metrics.json + report.md only

# --- windows ---------------------------------------------------------------------------------------
synthetic: false         # true: sprite video with known displacements instead of a dataset
data_path: null          # an on-disk dlam episode dataset (dlam.data); "synthetic" also selects sprites
camera: null             # camera of the dataset (null: the dataset's only / default camera)
split: heldout           # the episodes the windows come from: heldout, train, or null (every episode)
gap: 10                  # k, frames per segment (paper: 10)
num_windows: 256
seed: 0                  # window sampling, shuffled-z references and the probe split
synthetic_data:          # used when synthetic
  video: sprites         # sprites | translation (a panning camera) | jittered_translation |
                         # pixel_noise_translation (a known per-episode uncertainty level)
  noise_levels: null     # the last two: levels dealt over the episodes (null: the video's defaults)
  num_episodes: 32
  sprite_size: 12
  num_distractors: 0
  seed: 1                # keep it different from the pretraining video's seed

# --- networks ---------------------------------------------------------------------------------------
device: cpu
precision: auto          # auto (bf16 autocast where native, else fp32) | bf16 | fp32: encoder /
                         # decoder passes; metrics always fp32
# untrained.model: ModelConfig fields of checkpoint=untrained:<variant> (from the model_size group:
# pick another with model_size@untrained.model=paper, or override untrained.model.image_size=32).

# --- what to measure --------------------------------------------------------------------------------
eval:
  relation_spans: 10     # residuals over k ... 10k
  reconstruction_spans: 5  # reconstruction over k ... 5k
  batch_size: 32         # windows per encoder / decoder call
  change_threshold: 0.1  # change region: max_c |target - source| > this
  num_examples: 4
  probe_ridge: null      # ridge λ; null: chosen by episode-grouped CV on the fit episodes
  probe_train_fraction: 0.5
thresholds:
  min_zero_gap_db: 0.5
  min_shuffled_gap_db: 0.5
  min_rms: 0.001
  kl_threshold: 0.01
  var_threshold: 0.01

# The named preset of this run (preset=NAME on the command line: dlam.configs.presets).
preset:
  name: null
  departures: []

hydra:
  run:
    dir: ${output_dir}
  job:
    chdir: false
