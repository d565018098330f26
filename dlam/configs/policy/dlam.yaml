# Flow-matching policy that jointly generates the action chunk and, per view, the latent-mean
# chunk of a frozen pretrained encoder (paper §3.4). policy=action_only drops the latent streams.
name: dlam
latent_streams: true
horizon: 5           # H (ALAM release: 5)
replan_every: 5      # executed actions between re-plans
width: 128
depth: 4
num_heads: 4
mlp_ratio: 4.0
image_encoder: cnn   # cnn | patch
patch_size: 16       # image_encoder=patch only
latent_tokens: flat  # flat (K*d -> one token per view and step) | per_latent (K tokens)
attention: block_causal  # block_causal | full
num_steps: 10        # Euler steps at inference
use_state: true
action_clip: 1.0     # MetaWorld actions lie in [-1, 1]; null disables the clamp (data units)
normalization: mean_std  # mean_std: actions, state and latent targets per-dimension normalised
                         # (stats: the split's actions/state, the labels' latents; stored in the
                         # checkpoint) | none: raw values, the former behaviour
loss:
  error: l1          # l1 (public ALAM release) | mse
  action_coef: 1.0   # lambda_u
  latent_coef: 1.0   # lambda_m, every view
