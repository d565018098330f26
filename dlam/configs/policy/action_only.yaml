# The action-only baseline: the same actor and loss with the latent streams removed.
defaults:
  - dlam
  - _self_
name: action_only
latent_streams: false
