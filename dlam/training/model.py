"""Factories from the ``model`` and ``model_size`` config groups to a :class:`DLAMLoss`."""

from __future__ import annotations

import inspect
from collections.abc import Mapping
from typing import Any

from dlam.modules import ModelConfig, build_model
from dlam.objectives import DLAMLoss
from dlam.variants import get_variant

__all__ = ["LOSS_OPTIONS", "make_loss", "make_model_config", "split_model_group"]

#: Keyword arguments of :class:`DLAMLoss` the trainer owns, not a ``model`` group: it needs the
#: scalar (``reduction="mean"``) loss and keeps no target networks.
_TRAINER_OWNED = ("variant", "reduction", "delay_encoder", "delay_decoder")
#: Keyword arguments of :class:`DLAMLoss` a ``model`` group may set besides ``variant``.
LOSS_OPTIONS: tuple[str, ...] = tuple(
    name
    for name, p in inspect.signature(DLAMLoss.__init__).parameters.items()
    if p.kind is inspect.Parameter.KEYWORD_ONLY and name not in _TRAINER_OWNED
)


def make_model_config(cfg: Mapping[str, Any]) -> ModelConfig:
    """A :class:`ModelConfig` from the ``model_size`` group (its keys are ModelConfig fields)."""
    return ModelConfig.from_dict(dict(cfg))


def split_model_group(cfg: Mapping[str, Any]) -> tuple[str, dict[str, Any]]:
    """``(variant, loss_options)`` of a ``model`` group; unknown options are listed in the error."""
    values = dict(cfg)
    if "variant" not in values:
        raise ValueError(f"the model config needs a 'variant' key; got keys {sorted(values)}")
    variant = get_variant(values.pop("variant")).name
    unknown = sorted(set(values) - set(LOSS_OPTIONS))
    if unknown:
        raise ValueError(
            f"unknown model (loss) options {unknown}; DLAMLoss accepts {sorted(LOSS_OPTIONS)}"
        )
    return variant, values


def make_loss(model_config: ModelConfig, variant: str, **loss_options: Any) -> DLAMLoss:
    """Build the encoder/decoder of ``variant`` at ``model_config`` and wrap them in the loss.

    Args:
        model_config: network sizes.
        variant: one of :data:`dlam.variants.VARIANTS`.
        **loss_options: :data:`LOSS_OPTIONS` (λ weights, free nats, ρ_max, ...).
    """
    encoder, decoder = build_model(model_config, variant)
    return DLAMLoss(encoder, decoder, variant=variant, **loss_options)
