"""The model under evaluation: encoder, decoder, variant and ρ, whatever trained it."""

from __future__ import annotations

import contextlib
from dataclasses import dataclass
from typing import Any, Protocol

import torch

from dlam.modules.encoder import TransitionOutput
from dlam.precision import Precision, resolve_precision
from dlam.variants import VariantSpec, get_variant

__all__ = ["EvalModel", "PairEncoder", "SourceDecoder"]


class PairEncoder(Protocol):
    """What evaluation needs from an encoder (:class:`~dlam.modules.TransitionEncoder` is one)."""

    num_latents: int
    latent_dim: int

    def encode_pairs(self, frames: torch.Tensor, pairs: list[tuple[int, int]]) -> TransitionOutput:
        """frames float ``[B, T, C, H, W]`` in [0, 1] → ``loc, log_var [P, B, K, d]``."""
        ...


class SourceDecoder(Protocol):
    """What evaluation needs from a decoder (:class:`~dlam.modules.SourceConditionedDecoder`)."""

    def __call__(self, source: torch.Tensor, loc: torch.Tensor) -> torch.Tensor:
        """source ``[B, C, H, W]``, loc ``[B, K, d]`` → prediction ``[B, C, H, W]``."""
        ...


def _preset_of(pretrained: Any) -> dict[str, Any]:
    """``{"preset": {"name", "departures"}}`` of the run config, or ``{}`` without a preset."""
    preset = (getattr(pretrained, "config", None) or {}).get("preset") or {}
    return {"preset": dict(preset)} if preset.get("name") else {}


@dataclass
class EvalModel:
    """A transition model as the evaluation sees it.

    Attributes:
        encoder: a :class:`PairEncoder`.
        decoder: a :class:`SourceDecoder`.
        variant: the variant spec; its ``operator`` drives cumulative composition and its
            ``distributional`` flag decides whether log-variances are used.
        rho: the model's ρ (ignored by the additive operator).
        name: a label for tables and plots.
        precision: the encoder and decoder passes' precision (metrics stay fp32): a resolved
            :class:`~dlam.precision.Precision`, or a setting (``"auto"``, ``"bf16"``,
            ``"fp32"``) resolved on the networks' device.
        info: free-form provenance (checkpoint path, step) copied into ``metrics.json``.
    """

    encoder: PairEncoder
    decoder: SourceDecoder
    variant: VariantSpec
    rho: float = 0.0
    name: str = "model"
    precision: Precision | str = "fp32"
    info: dict[str, Any] | None = None

    def __post_init__(self) -> None:
        self.variant = get_variant(self.variant)
        self.rho = float(self.rho)
        if not -1.0 < self.rho < 1.0:
            raise ValueError(f"rho={self.rho} must lie in (-1, 1)")
        if isinstance(self.precision, str):
            self.precision = resolve_precision(self.precision, self.device, announce=False)

    @classmethod
    def from_pretrained(
        cls, pretrained: Any, *, name: str | None = None, precision: Precision | str = "fp32"
    ) -> EvalModel:
        """Wrap what :func:`dlam.training.load_pretrained` returns.

        Args:
            pretrained: an object with ``.encoder``, ``.decoder``, ``.variant`` and ``.loss``
                (a :class:`~dlam.objectives.DLAMLoss` whose ``.rho`` is the learned ρ), and
                optionally ``.step``.

        Keyword Args:
            name (str, optional): label; defaults to the variant name.
            precision (Precision or str): of the network passes. Defaults to ``"fp32"``.
        """
        variant = get_variant(pretrained.variant)
        rho = float(pretrained.loss.rho.detach()) if pretrained.loss is not None else 0.0
        return cls(
            pretrained.encoder.eval(),
            pretrained.decoder.eval(),
            variant,
            rho,
            name or variant.name,
            precision,
            {"step": getattr(pretrained, "step", None), **_preset_of(pretrained)},
        )

    @property
    def log_var_bounds(self) -> tuple[float, float] | None:
        """``(ℓ_min, ℓ_max)`` of the encoder's Gaussian head, or ``None`` when it has none."""
        head = getattr(self.encoder, "head", None)
        if head is None or not hasattr(head, "log_var_min"):
            return None
        return float(head.log_var_min), float(head.log_var_max)

    @property
    def device(self) -> torch.device:
        """Where the networks live (the first parameter of the encoder or decoder; else CPU)."""
        for module in (self.encoder, self.decoder):
            parameters = getattr(module, "parameters", None)
            if callable(parameters):
                for param in parameters():
                    return param.device
        return torch.device("cpu")

    def network_context(self, device: torch.device) -> contextlib.AbstractContextManager:
        """bf16 autocast when :attr:`precision` is bf16, else a no-op."""
        if not self.precision.bf16:
            return contextlib.nullcontext()
        return torch.autocast(device_type=device.type, dtype=torch.bfloat16)

    def describe(self) -> dict[str, Any]:
        """The ``"model"`` entry of ``metrics.json``."""
        return {
            "name": self.name,
            "variant": self.variant.name,
            "operator": self.variant.operator,
            "distributional": self.variant.distributional,
            "head": self.variant.head,
            "rho": self.rho,
            "num_latents": int(self.encoder.num_latents),
            "latent_dim": int(self.encoder.latent_dim),
            "precision": self.precision.describe(),
            **(self.info or {}),
        }
