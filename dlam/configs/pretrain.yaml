# Pretraining recipe: python -m dlam.recipes.pretrain model=<variant> model_size=cpu data=synthetic
# Groups: model (the variant and its loss weights), model_size (ModelConfig fields), data (triplet
# source), optim (AdamW + schedule), trainer (loop), logger (TorchRL logger backend).
defaults:
  - model: dlam
  - model_size: cpu
  - data: synthetic
  - optim: adamw
  - trainer: default
  - logger: csv
  - _self_

# Everything of the run goes here: checkpoints/, logs/, .hydra/. A fixed name (no timestamp) so that
# resume=true finds the interrupted run; a directory holding checkpoints is never overwritten.
output_dir: runs/pretrain/${model.variant}-seed${trainer.seed}
# Triplet sampling from the on-disk datasets (data=metaworld|video_folder|lerobot, read at data.path);
# the synthetic source uses data.gap instead.
sampler:
  gaps: 10        # frame gap k (paper: 10), or a list to draw from per triplet
  cameras: null   # null: every camera of the dataset
  split: train

# Continue from output_dir/checkpoints/latest (starts fresh when there is none yet).
resume: false

# The named preset of this run (preset=NAME on the command line: dlam.configs.presets).
preset:
  name: null
  departures: []

hydra:
  run:
    dir: ${output_dir}
  job:
    chdir: false
