"""Loading a pretrained DLAM (or baseline) from a checkpoint, for evaluation and policy transfer."""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import torch

from dlam.modules import ModelConfig, SourceConditionedDecoder, TransitionEncoder
from dlam.objectives import DLAMLoss
from dlam.training.checkpoint import (
    CheckpointError,
    load_weights,
    read_checkpoint_config,
    weights_digest,
)
from dlam.training.model import make_loss
from dlam.variants import VariantSpec, get_variant

__all__ = ["Pretrained", "checkpoint_description", "load_pretrained"]


def checkpoint_description(
    *,
    variant: str,
    model_config: ModelConfig,
    loss_options: dict[str, Any],
    config: dict[str, Any],
) -> dict[str, Any]:
    """The ``config.json`` of a checkpoint: what :func:`load_pretrained` rebuilds the model from.

    Keys: ``variant`` (str), ``model_config`` (the :class:`ModelConfig` fields),
    ``loss_options`` (the :class:`DLAMLoss` keyword arguments), ``config`` (the resolved run
    config).
    """
    return {
        "variant": variant,
        "model_config": model_config.to_dict(),
        "loss_options": dict(loss_options),
        "config": config,
    }


@dataclass
class Pretrained:
    """A pretrained transition model.

    Attributes:
        encoder: the transition encoder F_φ (``loc, log_var = encoder(source, target)``,
            ``[B, C, H, W]`` frames → ``[B, K, d]``), in eval mode.
        decoder: the source-conditioned decoder D_ω (``decoder(source, loc)`` → ``[B, C, H, W]``).
        loss: the :class:`DLAMLoss` holding both, with the trained ρ (``loss.rho``).
        variant: the variant name (see :attr:`spec`).
        model_config: the network sizes.
        config: the resolved run config the checkpoint was trained with.
        step: optimizer updates done when it was saved.
        path: the checkpoint (or pretrained folder) directory.
        loss_options: the :class:`DLAMLoss` keyword arguments it was built with (λ weights, free
            nats, ρ_max, ...); a pretrained folder records them to rebuild the loss.
    """

    encoder: TransitionEncoder
    decoder: SourceConditionedDecoder
    loss: DLAMLoss
    variant: str
    model_config: ModelConfig
    config: dict[str, Any] = field(default_factory=dict)
    step: int = 0
    path: Path | None = None
    loss_options: dict[str, Any] = field(default_factory=dict)

    @classmethod
    def from_loss(
        cls,
        loss: DLAMLoss,
        description: dict[str, Any],
        *,
        step: int,
        path: Path,
        device: torch.device | str = "cpu",
    ) -> Pretrained:
        """The pretrained model of ``loss`` (its weights in place, moved to ``device`` in eval
        mode) and the description it was built from (``variant``, ``model_config``,
        ``loss_options``, ``config``: a checkpoint's or a pretrained folder's ``config.json``)."""
        loss.to(device).eval()
        return cls(
            encoder=loss.encoder,
            decoder=loss.decoder,
            loss=loss,
            variant=get_variant(description["variant"]).name,
            model_config=ModelConfig.from_dict(description["model_config"]),
            config=dict(description.get("config") or {}),
            step=step,
            path=path,
            loss_options=dict(description.get("loss_options") or {}),
        )

    def save_pretrained(self, directory: str | os.PathLike, *, overwrite: bool = False) -> Path:
        """Write a self-describing folder; see :func:`dlam.training.save_pretrained`."""
        from dlam.training.pretrained_folder import save_pretrained

        return save_pretrained(self, directory, overwrite=overwrite)

    @classmethod
    def from_pretrained(
        cls, directory: str | os.PathLike, *, device: torch.device | str = "cpu"
    ) -> Pretrained:
        """Load a folder written by :meth:`save_pretrained` (safetensors and JSON only).

        Raises:
            PretrainedFolderError: not a dlam pretrained folder, or one holding a policy.
        """
        from dlam.training.pretrained_folder import ENCODER_KIND, from_pretrained

        return from_pretrained(directory, kind=ENCODER_KIND, device=device)

    @property
    def spec(self) -> VariantSpec:
        """The :class:`~dlam.variants.VariantSpec` of :attr:`variant`."""
        return get_variant(self.variant)

    @property
    def weights_digest(self) -> str:
        """The sha256 of the model's weights (encoder, decoder, ρ;
        :func:`~dlam.training.checkpoint.weights_digest`)."""
        return weights_digest(self.loss)

    @property
    def rho(self) -> float:
        """The trained ρ (0 for variants without a learned correlation)."""
        return float(self.loss.rho.detach())


def load_pretrained(path: str | os.PathLike, *, device: torch.device | str = "cpu") -> Pretrained:
    """Rebuild the model of a pretraining checkpoint and load its weights.

    Args:
        path: a checkpoint directory, a ``checkpoints`` directory or a run output directory (the
            ``latest`` checkpoint is taken), or a pretrained folder
            (:func:`~dlam.training.save_pretrained`; loaded with ``Pretrained.from_pretrained``).

    Keyword Args:
        device: where to put the modules.

    Returns:
        A :class:`Pretrained` with every module in eval mode.

    Raises:
        CheckpointError: the checkpoint is missing, truncated, corrupt or foreign.

    Examples:
        >>> pre = load_pretrained("runs/pretrain/dlam-seed0")  # doctest: +SKIP
        >>> loc, log_var = pre.encoder(source, target)  # doctest: +SKIP
    """
    from dlam.training.pretrained_folder import is_pretrained_folder

    if is_pretrained_folder(path):
        return Pretrained.from_pretrained(path, device=device)
    directory, description = read_checkpoint_config(path)
    try:
        variant = get_variant(description["variant"]).name
        model_config = ModelConfig.from_dict(description["model_config"])
        loss_options = dict(description["loss_options"])
    except (KeyError, TypeError, ValueError) as err:
        raise CheckpointError(f"{directory}/config.json does not describe a model: {err}") from err
    loss = make_loss(model_config, variant, **loss_options)
    step = load_weights(loss, directory, device=device)
    return Pretrained.from_loss(loss, description, step=step, path=directory, device=device)
