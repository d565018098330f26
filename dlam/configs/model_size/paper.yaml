# Paper-sized: 224 px, ViT-B-like width 768, 12 + 12 blocks, K = 7, d = 128 (public ALAM release).
# Fields of dlam.modules.ModelConfig; the one source of dlam.modules.MODEL_PRESETS['paper'].
image_size: 224
patch_size: 16
channels: 3
width: 768
encoder_depth: 12
decoder_depth: 12
num_heads: 12
mlp_ratio: 4.0
num_latents: 7
latent_dim: 128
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
