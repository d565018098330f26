# Policy training: python -m dlam.recipes.train_policy data_path=<dataset> [policy=action_only]
defaults:
  - policy: dlam
  - optim: adamw
  - logger: csv
  - _self_

data_path: ???
views: null          # null: every camera of the dataset
split: train
# Where the latent targets come from (policy.latent_streams=true only):
#   labels  - precomputed by python -m dlam.recipes.label (labels_path, default <data_path>.latents)
#   encoder - run the frozen encoder of encoder_checkpoint on every batch
latent_source: labels
labels_path: null
encoder_checkpoint: null

output_dir: runs/policy/${policy.name}-seed${trainer.seed}
resume: false

trainer:
  steps: 20000
  batch_size: 32
  seed: 0
  precision: auto    # auto (bf16 autocast where native, else fp32) | bf16 | fp32
  grad_clip: 1.0     # max gradient norm; null disables
  log_every: 50
  checkpoint_every: 1000
  keep_checkpoints: 3
  num_threads: null
  progress: true

optim:
  warmup_steps: 500

hydra:
  run:
    dir: ${output_dir}
  job:
    chdir: false
