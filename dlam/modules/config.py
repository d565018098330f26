"""Model sizes and the factory that builds an encoder/decoder pair for a variant."""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields

from dlam.configs import load_yaml
from dlam.modules.decoder import SourceConditionedDecoder
from dlam.modules.encoder import RelationalEncoder, TransitionEncoder
from dlam.modules.gaussian import GaussianHead
from dlam.modules.quantizer import VectorQuantizer
from dlam.variants import VariantSpec, get_variant

__all__ = ["MODEL_PRESETS", "ModelConfig", "build_decoder", "build_encoder", "build_model"]


@dataclass
class ModelConfig:
    """Sizes of the encoder and decoder (one config group in hydra: ``model_size``).

    Attributes:
        image_size: frame side in pixels (square frames).
        patch_size: patch side.
        channels: image channels.
        width: Transformer width of encoder and decoder.
        encoder_depth, decoder_depth: number of Transformer blocks.
        num_heads: attention heads.
        mlp_ratio: MLP hidden width / width.
        num_latents: K, transition tokens per pair.
        latent_dim: d, width of one token.
        stem: tokenizer stem, ``"patch"`` or ``"conv"``.
        attn_impl: ``"math"`` or ``"sdpa"``.
        fusion: encoder frame fusion, ``"late"`` (separate tokens per frame) or ``"early"``
            (channel-stacked pair, half the sequence).
        decoder_source_mask_ratio: fraction of source tokens the decoder sees masked in training
            (a departure from the paper; 0 = off).
        decoder_latent_broadcast: also add a linear map of all means to every source token in
            the decoder (a departure from the paper; off).
        decoder_latent_norm: the decoder reads the means divided by their root mean square
            (:class:`dlam.modules.LatentScaleNorm`; a departure from the paper; off).
        log_var_min, log_var_max: the clip bounds ℓ_min, ℓ_max.
        log_var_init: the untrained encoder's log-variance, the same for every input (the
            log-variance half of the encoder's output layer gets this bias and a zero weight; a
            departure from the paper, which does not set it; must lie strictly inside the clip
            bounds). ``None`` (the default) keeps the layer's default initialisation, where ℓ
            starts near 0.
        quantize: VQ the means (``lam`` only, the Genie/LAPA-style baseline).
        num_codes: VQ codebook size.
        vq_beta: VQ commitment weight.
    """

    image_size: int = 64
    patch_size: int = 8
    channels: int = 3
    width: int = 192
    encoder_depth: int = 4
    decoder_depth: int = 4
    num_heads: int = 3
    mlp_ratio: float = 4.0
    num_latents: int = 4
    latent_dim: int = 32
    stem: str = "patch"
    attn_impl: str = "math"
    fusion: str = "late"
    decoder_source_mask_ratio: float = 0.0
    decoder_latent_broadcast: bool = False
    decoder_latent_norm: bool = False
    log_var_min: float = -10.0
    log_var_max: float = 2.0
    log_var_init: float | None = None
    quantize: bool = False
    num_codes: int = 64
    vq_beta: float = 0.25

    @classmethod
    def from_dict(cls, values: dict) -> ModelConfig:
        """Build from a (hydra) mapping; unknown fields are an error that lists the valid ones."""
        names = {f.name for f in fields(cls)}
        unknown = sorted(set(values) - names)
        if unknown:
            raise ValueError(f"unknown model fields {unknown}; valid fields are {sorted(names)}")
        return cls(**values)

    def to_dict(self) -> dict:
        return asdict(self)


#: Model sizes, read from the hydra config group ``dlam/configs/model_size/`` (the one place they
#: are written): ``cpu``, the CPU default (64 px, about 4 M parameters), and ``paper``, the
#: paper-sized preset (ViT-B-like, K = 7, d = 128 as in the public ALAM release).
MODEL_PRESETS: dict[str, ModelConfig] = {
    name: ModelConfig.from_dict(load_yaml("model_size", name)) for name in ("cpu", "paper")
}


def _trunk_kwargs(config: ModelConfig, depth: int) -> dict:
    """The tokenizer and Transformer sizes that the encoder and decoder share."""
    return dict(
        image_size=config.image_size,
        patch_size=config.patch_size,
        width=config.width,
        depth=depth,
        num_heads=config.num_heads,
        num_latents=config.num_latents,
        latent_dim=config.latent_dim,
        channels=config.channels,
        mlp_ratio=config.mlp_ratio,
        stem=config.stem,
        attn_impl=config.attn_impl,
    )


def build_encoder(config: ModelConfig, variant: str | VariantSpec) -> TransitionEncoder:
    """The transition encoder for ``variant`` (its head mode comes from the variant)."""
    spec = get_variant(variant)
    if config.quantize and spec.name != "lam":
        raise ValueError(f"quantize=True is the VQ 'lam' baseline; variant is {spec.name!r}")
    if config.log_var_init is not None and not (
        config.log_var_min < config.log_var_init < config.log_var_max
    ):
        raise ValueError(
            f"log_var_init={config.log_var_init} must lie strictly inside the clip bounds "
            f"({config.log_var_min}, {config.log_var_max}), where the clip passes a gradient"
        )
    relational = RelationalEncoder(
        **_trunk_kwargs(config, config.encoder_depth),
        fusion=config.fusion,
        log_var_init=config.log_var_init,
    )
    head = GaussianHead(
        mode=spec.head, log_var_min=config.log_var_min, log_var_max=config.log_var_max
    )
    quantizer = (
        VectorQuantizer(config.num_codes, config.latent_dim, beta=config.vq_beta)
        if config.quantize
        else None
    )
    return TransitionEncoder(relational, head, quantizer=quantizer)


def build_decoder(config: ModelConfig) -> SourceConditionedDecoder:
    """The source-conditioned decoder of ``config``."""
    return SourceConditionedDecoder(
        **_trunk_kwargs(config, config.decoder_depth),
        source_mask_ratio=config.decoder_source_mask_ratio,
        latent_broadcast=config.decoder_latent_broadcast,
        latent_norm=config.decoder_latent_norm,
    )


def build_model(
    config: ModelConfig, variant: str | VariantSpec
) -> tuple[TransitionEncoder, SourceConditionedDecoder]:
    """``(encoder, decoder)`` for a variant."""
    return build_encoder(config, variant), build_decoder(config)
