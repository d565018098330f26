"""The tiny model sizes shared by the tests (fast on 2 cores)."""

TINY_MODEL_SIZES = dict(
    image_size=16,
    patch_size=8,
    width=32,
    encoder_depth=1,
    decoder_depth=1,
    num_heads=2,
    num_latents=2,
    latent_dim=4,
)
