"""The pretraining loop: :class:`~dlam.training.Trainer` on a :class:`~dlam.objectives.DLAMLoss`.

What pretraining adds to the shared loop: the relation warm-up counter of the loss continues from
a resumed step, the progress bar shows ρ and σ, throughput counts triplets, a resume must
share the model, data and optimiser settings with its checkpoint, and the trainer's ``watch``
(:class:`~dlam.training.watch.LatentWatch`, built by
:func:`~dlam.training.watch.make_latent_watch`) shows every ``trainer.eval_every`` steps whether
the decoder uses the latent.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import torch

from dlam.objectives import DLAMLoss
from dlam.training.data import TripletStream
from dlam.training.trainer import TRAINER_RESUME_MUST_MATCH, Trainer

__all__ = ["RESUME_MUST_MATCH", "PretrainTrainer"]

#: Config entries a resumed pretraining run must share with the checkpoint (dotted paths).
RESUME_MUST_MATCH = ("model", "model_size", "data", "optim", *TRAINER_RESUME_MUST_MATCH)


class PretrainTrainer(Trainer):
    """Runs the pretraining loop of one process.

    Args:
        loss (DLAMLoss): the objective with its encoder and decoder (on ``context.device``); the
            checkpoints hold its state dict (with ρ).
        optimizer (torch.optim.Optimizer): over ``loss.parameters()``.
        scheduler (torch.optim.lr_scheduler.LRScheduler): stepped once per update.
        stream (TripletStream): this rank's triplet batches.

    Keyword Args:
        **kwargs: the keyword arguments of :class:`~dlam.training.Trainer` (``config``,
            ``context``, ``checkpoints``, ``logger``, ``description``, ``log_dir``,
            ``log_name``, ``watch``); ``variant`` defaults to the loss's variant name, ``name`` to
            ``"pretrain <variant>"``, ``samples_name`` to ``"triplets"`` and
            ``resume_must_match`` to :data:`RESUME_MUST_MATCH`.
    """

    def __init__(
        self,
        loss: DLAMLoss,
        optimizer: torch.optim.Optimizer,
        scheduler: torch.optim.lr_scheduler.LRScheduler,
        stream: TripletStream,
        **kwargs: Any,
    ) -> None:
        variant = kwargs.pop("variant", loss.variant.name)
        kwargs.setdefault("name", f"pretrain {variant}")
        kwargs.setdefault("samples_name", "triplets")
        kwargs.setdefault("resume_must_match", RESUME_MUST_MATCH)
        super().__init__(loss, optimizer, scheduler, stream, variant=variant, **kwargs)

    def after_resume(self) -> None:
        """One training call per step: the relation warm-up continues from the resumed step."""
        self.loss.train_calls.fill_(self.step)

    def progress_postfix(self, metrics: Mapping[str, float]) -> dict[str, str]:
        """Loss, reconstruction MSE, ρ, mean σ and triplets per second."""
        return {
            "loss": f"{metrics['train/loss']:.4g}",
            "rec": f"{metrics['train/rec_mse']:.4g}",
            "rho": f"{metrics['train/rho']:.3f}",
            "sigma": f"{metrics['train/sigma_mean']:.3g}",
            "trip/s": f"{metrics['perf/triplets_per_s']:.0f}",
        }
