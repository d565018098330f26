# CPU default: 64 px frames, width 192, 4 + 4 blocks, K = 4, d = 32 (about 4 M parameters).
# Fields of dlam.modules.ModelConfig; the one source of dlam.modules.MODEL_PRESETS['cpu'].
image_size: 64
patch_size: 8
channels: 3
width: 192
encoder_depth: 4
decoder_depth: 4
num_heads: 3
mlp_ratio: 4.0
num_latents: 4
latent_dim: 32
stem: patch
attn_impl: math
fusion: late
decoder_source_mask_ratio: 0.0   # departure from the paper: masked source tokens in training
decoder_latent_broadcast: false  # departure from the paper: means added to every source token
decoder_latent_norm: false       # departure from the paper: decoder reads means / their RMS
log_var_min: -10.0
log_var_max: 2.0
log_var_init: null               # departure from the paper when set: the untrained encoder's log-variance
quantize: false
num_codes: 64
vq_beta: 0.25
