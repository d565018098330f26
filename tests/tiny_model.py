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

#: Overrides of the pretraining recipe: the tiny model on a small sprite video (a step takes
#: milliseconds), logged every step.
TINY_PRETRAIN_OVERRIDES = [
    *(f"model_size.{key}={value}" for key, value in TINY_MODEL_SIZES.items()),
    "data.num_episodes=8",
    "data.episode_length=16",
    "data.gap=3",
    "trainer=smoke",
    "trainer.num_threads=1",
    "trainer.precision=fp32",
    "optim.warmup_steps=2",
    "optim.lr=1e-3",
]


def randomise_decoder_output(decoder, seed: int = 0):
    """Give ``decoder`` (a :class:`~dlam.modules.SourceConditionedDecoder`) an output that
    depends on what it reads, and return it.

    The library starts the output layer at zero weights and bias 0.5, so an untrained decoder
    returns 0.5 whatever its source and means: a test of what the decoder reads would pass
    whatever it read. This redraws the output weights from a fixed-seed normal (the library's
    initialisation is left alone).
    """
    import torch

    weight = decoder.to_pixels.weight
    generator = torch.Generator().manual_seed(seed)
    with torch.no_grad():
        weight.copy_(torch.randn(weight.shape, generator=generator) / weight.shape[1] ** 0.5)
    return decoder
