"""The configuration of the flow-matching actor (stored in policy checkpoints)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, dataclass
from typing import Any

from dlam.modules.image_encoder import IMAGE_ENCODERS
from dlam.modules.normalization import NORMALIZATION_MODES

__all__ = ["ATTENTION_MODES", "LATENT_TOKEN_MODES", "FlowActorConfig"]

#: Valid ``attention`` values.
ATTENTION_MODES: tuple[str, ...] = ("block_causal", "full")
#: Valid ``latent_tokens`` values.
LATENT_TOKEN_MODES: tuple[str, ...] = ("flat", "per_latent")


@dataclass
class FlowActorConfig:
    """Everything that rebuilds a :class:`~dlam.modules.FlowMatchingActor` (stored in policy
    checkpoints).

    Attributes:
        action_dim: A.
        horizon: chunk length H.
        views: camera views conditioned on (current frame of each).
        image_size: square frame side of every view.
        instructions: the instruction vocabulary (the rows of the instruction table,
            :class:`~dlam.modules.InstructionEmbedding`).
        latent_views: views whose latent means are generated (empty: action-only).
        num_latents, latent_dim: K and d of the latent targets.
        state_dim: S, or ``None`` to ignore the state.
        width, depth, num_heads, mlp_ratio: the Transformer.
        image_encoder: ``"cnn"`` or ``"patch"``.
        patch_size: patch side of ``"patch"``.
        latent_tokens: ``"flat"`` or ``"per_latent"``.
        attention: ``"block_causal"`` or ``"full"``.
        num_steps: Euler steps at inference.
        action_clip: generated actions are clamped to ``[-action_clip, action_clip]``
            (``None``: no clamp), in the data's units (after unnormalisation).
        normalization: ``"mean_std"`` (actions, state and latent targets normalised per
            dimension by the statistics of the actor's :class:`~dlam.modules.Normalizer`) or
            ``"none"`` (raw values; the default, so older checkpoints rebuild unchanged).

    Raises:
        ValueError: no views, latent views outside ``views``, latent sizes below 1 with latent
            views, an unknown ``attention`` / ``latent_tokens`` / ``image_encoder`` /
            ``normalization`` (the
            message lists the choices), or ``horizon`` / ``action_dim`` below 1.
    """

    action_dim: int
    horizon: int
    views: tuple[str, ...]
    image_size: int
    instructions: tuple[str, ...]
    latent_views: tuple[str, ...] = ()
    num_latents: int = 0
    latent_dim: int = 0
    state_dim: int | None = None
    width: int = 128
    depth: int = 4
    num_heads: int = 4
    mlp_ratio: float = 4.0
    image_encoder: str = "cnn"
    patch_size: int = 16
    latent_tokens: str = "flat"
    attention: str = "block_causal"
    num_steps: int = 10
    action_clip: float | None = 1.0
    normalization: str = "none"

    def __post_init__(self) -> None:
        self.views = tuple(self.views)
        self.latent_views = tuple(self.latent_views)
        self.instructions = tuple(self.instructions)
        if not self.views:
            raise ValueError("FlowActorConfig.views is empty; the actor needs at least one view")
        unknown = [v for v in self.latent_views if v not in self.views]
        if unknown:
            raise ValueError(f"latent_views {unknown} are not among views {list(self.views)}")
        if self.latent_views and (self.num_latents < 1 or self.latent_dim < 1):
            raise ValueError(
                f"latent streams need num_latents and latent_dim >= 1, got K={self.num_latents}, "
                f"d={self.latent_dim}"
            )
        for name, value, choices in (
            ("attention", self.attention, ATTENTION_MODES),
            ("latent_tokens", self.latent_tokens, LATENT_TOKEN_MODES),
            ("image_encoder", self.image_encoder, IMAGE_ENCODERS),
            ("normalization", self.normalization, NORMALIZATION_MODES),
        ):
            if value not in choices:
                raise ValueError(f"{name}={value!r}; expected one of {choices}")
        if self.horizon < 1 or self.action_dim < 1:
            raise ValueError(
                f"horizon={self.horizon} and action_dim={self.action_dim} must be >= 1"
            )

    def to_dict(self) -> dict[str, Any]:
        """JSON-serialisable fields."""
        out = asdict(self)
        for name in ("views", "latent_views", "instructions"):
            out[name] = list(out[name])
        return out

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> FlowActorConfig:
        """Inverse of :meth:`to_dict`."""
        return cls(**dict(data))
