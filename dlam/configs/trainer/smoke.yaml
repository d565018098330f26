# A few steps, logged and checkpointed often: CI smoke runs and debugging.
defaults:
  - default
  - _self_
steps: 6
batch_size: 4
log_every: 1
checkpoint_every: 3
progress: false
