# Policy training: python -m dlam.recipes.train_policy data_path=<dataset> [policy=action_only]
defaults:
  - policy: dlam
  - optim: adamw
  - trainer: default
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

# The loop shared with pretraining (configs/trainer/, fields of dlam.training.TrainerConfig); the
# policy's own defaults:
trainer:
  keep_checkpoints: 3
  device: cpu        # the policy trains on the CPU unless asked (trainer.device=cuda|auto)

optim:
  warmup_steps: 500

hydra:
  run:
    dir: ${output_dir}
  job:
    chdir: false
