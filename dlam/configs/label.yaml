# Latent labels: python -m dlam.recipes.label checkpoint=<pretraining run> data_path=<dataset>
# Writes <data_path>.latents (or out_path): per view, mu(T -> T+1) for every frame T.
defaults:
  - override hydra/job_logging: disabled
  - _self_

checkpoint: ???
data_path: ???
out_path: null
views: null        # null: every camera of the dataset
batch_size: 64
device: cpu
precision: auto    # auto (bf16 autocast where native, else fp32) | bf16 | fp32: encoder passes
num_threads: null
overwrite: false
progress: true

hydra:
  output_subdir: null
  run:
    dir: .
  job:
    chdir: false
