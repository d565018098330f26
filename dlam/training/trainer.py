"""The training loop of pretraining and policy training: autocast where bf16 is native, gradient
clipping, a NaN/Inf guard before every update, DDP, logging, checkpoints, exact resume.

One step ``s`` (counted from 1) draws this rank's batch of ``s`` from a
:class:`~dlam.training.data.BatchStream`, computes the loss module on it (under bf16 autocast where
:mod:`dlam.precision` chooses it) and sums its ``loss_*`` entries into the objective,
backpropagates (DDP averages gradients), clips the global gradient norm, checks every loss entry
and the gradient norm for NaN/Inf, then updates the weights and the learning rate. Metrics are
summed on-device and reduced once per ``log_every`` steps. Every ``eval_every`` steps rank 0 runs
the optional watch (:class:`TrainingWatch`; pretraining's is
:class:`~dlam.training.watch.LatentWatch`) in evaluation mode, without gradients and with the
global RNG forked, so that the training numbers are those of a run without it; its time is left
out of the throughput.

What differs between the recipes is passed in (the model whose weights are saved, the checkpoint
variant, the config entries a resume must share, the throughput's unit) or overridden in a
subclass: :meth:`Trainer.after_resume` and :meth:`Trainer.progress_postfix`
(:class:`~dlam.training.pretraining.PretrainTrainer` uses both).
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import Any, Protocol

import torch
from tensordict import TensorDict, TensorDictBase
from torch import nn
from torchrl.objectives import LossModule
from torchrl.record.loggers import Logger
from tqdm.auto import tqdm

from dlam.objectives import check_finite_losses
from dlam.precision import PRECISIONS, Precision, resolve_precision
from dlam.training.checkpoint import (
    CheckpointError,
    CheckpointManager,
    capture_rng_state,
    load_trainer_state,
    load_weights,
    read_checkpoint_config,
    restore_rng_state,
)
from dlam.training.data import BatchStream
from dlam.training.distributed import DistributedContext, all_reduce_sum, wrap_ddp
from dlam.training.logging import logger_resume_state, make_logger, truncate_csv_scalars
from dlam.training.metrics import MetricMeter
from dlam.training.optim import gradient_step

__all__ = [
    "PRECISIONS",
    "TRAINER_RESUME_MUST_MATCH",
    "NonFiniteLossError",
    "TrainSummary",
    "Trainer",
    "TrainerConfig",
    "TrainingWatch",
    "run_directory",
    "sum_loss_terms",
]

log = logging.getLogger(__name__)

#: The ``trainer`` entries every resumed run must share with its checkpoint (dotted paths).
TRAINER_RESUME_MUST_MATCH = (
    "trainer.steps",
    "trainer.batch_size",
    "trainer.seed",
    "trainer.precision",
    "trainer.grad_clip",
)


#: ``trainer.pt``'s key of the data stream state; policy runs written before the shared loop
#: saved their sampler's under ``sampler`` (still read, so such runs resume).
_DATA_STATE, _LEGACY_DATA = "data", "sampler"


class NonFiniteLossError(FloatingPointError):
    """A loss term or the gradient norm became NaN/Inf; the message names the step and term."""


@dataclass
class TrainerConfig:
    """The ``trainer`` config group (``configs/trainer/``) of pretraining and policy training.

    Attributes:
        steps: optimizer updates of the run.
        batch_size: global samples (triplets, action chunks) per step (split evenly over
            processes).
        precision: ``"auto"`` (bf16 autocast where the device multiplies bf16 natively, else
            fp32; :func:`dlam.precision.resolve_precision`), ``"bf16"`` (autocast; losses stay
            fp32) or ``"fp32"``.
        grad_clip: max global gradient norm; ``None`` or 0 disables clipping (the norm is still
            logged).
        checkpoint_every: steps between periodic checkpoints (the last step is always saved).
        keep_checkpoints: keep at most this many periodic checkpoints (``None``: all).
        log_every: steps between logged means.
        seed: seeds the model initialisation, the data stream and the loss's noise.
        device: ``"auto"``, ``"cpu"``, ``"cuda"`` (the local rank's GPU) or a torch device string.
        compile: wrap the objective in :func:`torch.compile`.
        num_threads: intra-op CPU threads per process (``None``: torch's default).
        nan_check_every: steps between NaN/Inf checks (each check is a host sync on GPU); steps
            that log or checkpoint are always checked.
        stop_after: debug: leave the loop after this global step without the final checkpoint,
            as a killed run would (``None``: run to ``steps``).
        progress: show a tqdm progress bar on rank 0.
        eval_every: steps between evaluations of the trainer's watch (0: never; pretraining's
            watch decodes a fixed held-out batch, :mod:`dlam.training.watch`; policy training has
            none, so it ignores this).
        eval_windows: triplets of the watched batch (at least 2).
        eval_min_gap_db: the watch's "latent not used" threshold on PSNR(true z) − PSNR(z = 0).
        eval_patience: evaluations in a row under ``eval_min_gap_db`` before the warning.
    """

    steps: int = 20000
    batch_size: int = 32
    precision: str = "auto"
    grad_clip: float | None = 1.0
    checkpoint_every: int = 1000
    keep_checkpoints: int | None = None
    log_every: int = 50
    seed: int = 0
    device: str = "auto"
    compile: bool = False
    num_threads: int | None = None
    nan_check_every: int = 1
    stop_after: int | None = None
    progress: bool = True
    eval_every: int = 0
    eval_windows: int = 4
    eval_min_gap_db: float = 0.5
    eval_patience: int = 3

    def __post_init__(self) -> None:
        if self.precision not in PRECISIONS:
            raise ValueError(f"trainer.precision={self.precision!r}; expected one of {PRECISIONS}")
        for name in (
            "steps",
            "batch_size",
            "checkpoint_every",
            "log_every",
            "nan_check_every",
            "eval_patience",
        ):
            if getattr(self, name) < 1:
                raise ValueError(f"trainer.{name} must be >= 1, got {getattr(self, name)}")
        if self.eval_every < 0:
            raise ValueError(f"trainer.eval_every must be >= 0 (0: off), got {self.eval_every}")
        if self.eval_windows < 2:
            raise ValueError(f"trainer.eval_windows must be >= 2, got {self.eval_windows}")

    @classmethod
    def from_dict(cls, values: Mapping[str, Any]) -> TrainerConfig:
        """Build from the hydra group; unknown keys are an error listing the valid ones."""
        names = {f.name for f in fields(cls)}
        unknown = sorted(set(values) - names)
        if unknown:
            raise ValueError(f"unknown trainer options {unknown}; valid options: {sorted(names)}")
        return cls(**values)

    def configure_process(self) -> None:
        """Set torch's intra-op threads (``num_threads``) and seed its global generator."""
        if self.num_threads:
            torch.set_num_threads(self.num_threads)
        torch.manual_seed(self.seed)


class TrainingWatch(Protocol):
    """What :class:`Trainer` runs every ``eval_every`` steps on rank 0 (in evaluation mode, under
    ``torch.no_grad()``, the global RNG forked); its state is saved with the checkpoints."""

    def __call__(
        self, loss: LossModule, *, step: int, logger: Logger | None, precision: Precision
    ) -> dict[str, float]:
        """Evaluate ``loss``'s networks at ``step``, log through ``logger``; the logged scalars."""
        ...

    def state_dict(self) -> dict[str, Any]:
        """What a resumed run needs to continue the watch (JSON-like, in ``trainer.pt``)."""
        ...

    def load_state_dict(self, state: Mapping[str, Any]) -> None:
        """Continue from a :meth:`state_dict` (``{}`` for checkpoints written without a watch)."""
        ...


@contextmanager
def _evaluating(module: nn.Module, device: torch.device) -> Iterator[None]:
    """``module`` in evaluation mode, no gradients, the global RNG (and the device's) forked."""
    was_training = module.training
    devices = [device] if device.type == "cuda" else []
    with torch.random.fork_rng(devices=devices), torch.no_grad():
        module.eval()
        try:
            yield
        finally:
            module.train(was_training)


@dataclass
class TrainSummary:
    """What :meth:`Trainer.train` returns.

    Attributes:
        step: the last completed step.
        metrics: the last logged metrics (``train/...``, ``perf/...``, and ``watch/...`` of the
            last evaluation of the watch).
        checkpoint: the newest checkpoint directory (``None`` if none was written).
    """

    step: int
    metrics: dict[str, float]
    checkpoint: Path | None


def sum_loss_terms(losses: TensorDictBase) -> torch.Tensor:
    """The objective: the sum of every ``loss_*`` entry (TorchRL's convention; each is weighted).

    Raises:
        ValueError: ``losses`` holds no ``loss_*`` entry (its keys are listed).
    """
    terms = [value for key, value in losses.items() if key.startswith("loss_")]
    if not terms:
        raise ValueError(
            f"the loss module returned no loss_* entry; its keys: {list(losses.keys())}"
        )
    return sum(terms)


class _Objective(nn.Module):
    """``batch -> (total, losses)``; returning the total as a tensor lets DDP see the graph."""

    def __init__(self, loss: LossModule) -> None:
        super().__init__()
        self.loss = loss

    def forward(self, batch: TensorDictBase) -> tuple[torch.Tensor, TensorDict]:
        losses = self.loss(batch)
        return sum_loss_terms(losses), losses


def _dotted(config: Mapping[str, Any], path: str) -> Any:
    value: Any = config
    for part in path.split("."):
        value = value.get(part) if isinstance(value, Mapping) else None
    return value


def run_directory(
    output_dir: str | Path, logger_config: Mapping[str, Any], *, keep_checkpoints: int | None
) -> dict[str, Any]:
    """The :class:`Trainer` keyword arguments of a run written to ``output_dir``.

    Args:
        output_dir: the run's directory.
        logger_config: the ``logger`` config group (``backend``, ``exp_name``, ...).

    Keyword Args:
        keep_checkpoints: periodic checkpoints kept (``None``: all).

    Returns:
        ``checkpoints`` (a :class:`CheckpointManager` of ``output_dir/checkpoints``), ``log_dir``
        (``output_dir`` for a CSV logger, whose rows past a resumed checkpoint are dropped, else
        ``None``) and ``log_name`` (the logger's ``exp_name``).
    """
    output_dir = Path(output_dir)
    return {
        "checkpoints": CheckpointManager(output_dir / "checkpoints", keep=keep_checkpoints),
        "log_dir": output_dir if logger_config.get("backend") == "csv" else None,
        "log_name": logger_config.get("exp_name", "logs"),
    }


class Trainer:
    """Runs the training loop of one process on any TorchRL loss module and batch stream.

    Args:
        loss (LossModule): the objective (on ``context.device``); its ``loss_*`` outputs are
            summed (:func:`sum_loss_terms`), every other scalar output is logged as a diagnostic.
        optimizer (torch.optim.Optimizer): over the trained parameters.
        scheduler (torch.optim.lr_scheduler.LRScheduler): stepped once per update.
        stream (BatchStream): this rank's batches.

    Keyword Args:
        config (TrainerConfig): loop settings.
        context (DistributedContext): rank, world size, device.
        variant (str): the checkpoint's variant name (safetensors metadata and manifest).
        model (nn.Module, optional): whose state dict the checkpoints hold (default: ``loss``;
            a policy saves its actor).
        checkpoints (CheckpointManager, optional): where rank 0 writes checkpoints.
        logger (torchrl Logger, optional): rank 0's metric logger.
        description (dict): the checkpoint's ``config.json`` (the trainer adds ``step`` and
            ``precision``); its ``config`` entry is compared on resume.
        resume_must_match (sequence of str): dotted ``config`` entries a resumed run must share
            with its checkpoint. Defaults to :data:`TRAINER_RESUME_MUST_MATCH`.
        name (str): the progress bar's and the start message's label.
        samples_name (str, optional): logs ``perf/<samples_name>_per_s`` (global samples per
            second) when given.
        log_dir, log_name: where a CSV logger writes (to drop rows past a resumed checkpoint).
        watch (TrainingWatch, optional): run every ``config.eval_every`` steps on rank 0.
    """

    def __init__(
        self,
        loss: LossModule,
        optimizer: torch.optim.Optimizer,
        scheduler: torch.optim.lr_scheduler.LRScheduler,
        stream: BatchStream,
        *,
        config: TrainerConfig,
        context: DistributedContext,
        variant: str,
        model: nn.Module | None = None,
        checkpoints: CheckpointManager | None = None,
        logger: Logger | None = None,
        description: dict[str, Any] | None = None,
        resume_must_match: Sequence[str] = TRAINER_RESUME_MUST_MATCH,
        name: str = "train",
        samples_name: str | None = None,
        log_dir: str | Path | None = None,
        log_name: str = "logs",
        watch: TrainingWatch | None = None,
    ) -> None:
        self.loss = loss
        self.watch = watch
        self.model = loss if model is None else model
        self.optimizer = optimizer
        self.scheduler = scheduler
        self.stream = stream
        self.config = config
        self.context = context
        self.variant = variant
        self.checkpoints = checkpoints
        self.logger = logger
        self.description = description or {}
        self.resume_must_match = tuple(resume_must_match)
        self.name = name
        self.samples_name = samples_name
        self.log_dir = log_dir
        self.log_name = log_name
        self.step = 0
        #: the interrupted run's logger state after :meth:`resume` (give it to ``make_logger``).
        self.logger_state: dict[str, Any] = {}
        self.meter = MetricMeter(reduce=all_reduce_sum if context.distributed else None)
        objective: nn.Module = wrap_ddp(_Objective(loss), context)
        if config.compile:
            objective = torch.compile(objective)
        self.objective = objective
        self._params = [p for p in loss.parameters() if p.requires_grad]
        #: the resolved precision (logged once, recorded in every checkpoint's config)
        self.precision = resolve_precision(
            config.precision, context.device, announce=context.is_main
        )

    # -- hooks ----------------------------------------------------------------------------------

    def after_resume(self) -> None:
        """Called once the state of :attr:`step` is restored (restore step counters here)."""

    def progress_postfix(self, metrics: Mapping[str, float]) -> dict[str, str]:
        """The progress bar's postfix of one log step's ``metrics`` (default: the objective)."""
        return {"loss": f"{metrics['train/loss']:.4g}"}

    # -- resume ---------------------------------------------------------------------------------

    def _check_compatible(self, saved: Mapping[str, Any], path: Path) -> None:
        current = self.description.get("config", {})
        saved_config = saved.get("config", {})
        diffs = [
            f"{key}: checkpoint {_dotted(saved_config, key)!r} vs now {_dotted(current, key)!r}"
            for key in self.resume_must_match
            if _dotted(saved_config, key) != _dotted(current, key)
        ]
        if diffs:
            raise CheckpointError(
                f"cannot resume from {path}: the run's config changed:\n  "
                + "\n  ".join(diffs)
                + "\nresume with the original settings, or start a new run (another output_dir)"
            )

    def start(self, *, resume: bool) -> int:
        """Begin the run: :meth:`resume` it (``resume``), else refuse to overwrite checkpoints.

        Returns:
            The step training continues from.

        Raises:
            FileExistsError: the run directory already holds a checkpoint and ``resume`` is false.
        """
        if resume:
            return self.resume()
        latest = self.checkpoints.latest() if self.checkpoints is not None else None
        if latest is not None:
            raise FileExistsError(
                f"{self.checkpoints.root.parent} already holds a run (latest checkpoint "
                f"{latest.name}); pass resume=true to continue it, or choose another output_dir"
            )
        return self.step

    def start_logger(
        self,
        logger_config: Mapping[str, Any],
        *,
        log_dir: str | Path,
        config: Mapping[str, Any] | None = None,
    ) -> None:
        """On rank 0, set :attr:`logger` from the ``logger`` config group (after :meth:`start`:
        a resumed W&B run continues its stream).

        Args:
            logger_config: the keyword arguments of :func:`~dlam.training.make_logger`
                (``backend``, ``exp_name``, ...).

        Keyword Args:
            log_dir: the run's directory.
            config: the resolved run config, logged as hyper-parameters.
        """
        if self.context.is_main:
            self.logger = make_logger(
                **logger_config, log_dir=log_dir, resume_state=self.logger_state, config=config
            )

    def resume(self, path: str | Path | None = None) -> int:
        """Continue from a checkpoint (default: the run's ``latest``); returns its step.

        Restores weights, optimizer, scheduler, RNG, data stream and metric meter, drops CSV rows
        logged after the checkpoint, then calls :meth:`after_resume`. With no checkpoint yet,
        starts fresh.

        Raises:
            CheckpointError: the checkpoint is unreadable or its config differs in one of
                :attr:`resume_must_match`.
        """
        if path is None:
            path = self.checkpoints.latest() if self.checkpoints is not None else None
            if path is None:
                log.warning("resume=true but no checkpoint exists yet: starting from step 0")
                return 0
        directory, saved = read_checkpoint_config(path)
        self._check_compatible(saved, directory)
        before = saved.get("precision", {}).get("precision")
        if before is not None and before != self.precision.name:
            # the same setting (e.g. "auto") resolves differently on other hardware
            log.warning(
                "resuming a run trained in %s so far in %s (%s)",
                before,
                self.precision.name,
                self.precision.reason,
            )
        device = self.context.device
        step = load_weights(self.model, directory, device=device)
        # On the CPU: the optimizer moves its state to each parameter's device, RNG states stay CPU.
        state = load_trainer_state(directory, map_location="cpu")
        self.optimizer.load_state_dict(state["optimizer"])
        self.scheduler.load_state_dict(state["scheduler"])
        restore_rng_state(state["rng"])
        self.stream.load_state_dict(state[_DATA_STATE if _DATA_STATE in state else _LEGACY_DATA])
        self.meter.load_state_dict(state["meter"], device=device)
        if self.watch is not None:
            self.watch.load_state_dict(state.get("watch", {}))
        self.step = int(state["step"])
        if self.step != step:
            raise CheckpointError(f"{directory}: weights are from step {step}, state {self.step}")
        self.after_resume()
        self.logger_state = dict(state.get("logger", {}))
        if self.context.is_main and self.log_dir is not None:
            truncate_csv_scalars(self.log_dir, self.log_name, self.step)
        log.info("resumed from %s at step %d", directory, self.step)
        return self.step

    # -- one step -------------------------------------------------------------------------------

    def _check_finite(self, losses: TensorDict, step: int) -> None:
        finite = torch.stack([v.float().reshape(()) for v in losses.values()]).isfinite().all()
        if self.context.distributed:
            bad = (~finite).float().reshape(1)
            all_reduce_sum(bad)
            finite = bad[0] == 0
        if bool(finite):
            return
        latest = self.checkpoints.latest() if self.checkpoints is not None else None
        advice = (
            f"Training stopped before the update of step {step}; the last checkpoint "
            f"({latest if latest is not None else 'none written yet'}) is unaffected. Try a lower "
            "optim.lr, a trainer.grad_clip, or trainer.precision=fp32."
        )
        try:
            check_finite_losses(losses, step=step)
        except FloatingPointError as err:
            raise NonFiniteLossError(f"{err}. {advice}") from None
        raise NonFiniteLossError(f"non-finite loss at step {step} on another rank. {advice}")

    def _update(self, batch: TensorDictBase, step: int) -> TensorDict:
        with self.precision.autocast():
            total, losses = self.objective(batch)
        losses = losses.detach()
        losses.set("loss", total.detach())
        cfg = self.config
        checked = (
            step % cfg.nan_check_every == 0
            or step % cfg.log_every == 0
            or (step % cfg.checkpoint_every == 0 or step == cfg.steps)
        )

        def before_update(grad_norm: torch.Tensor) -> None:
            losses.set("grad_norm", grad_norm.detach())
            if checked:
                self._check_finite(losses, step)

        gradient_step(
            total,
            self.optimizer,
            self._params,
            max_norm=cfg.grad_clip if cfg.grad_clip else math.inf,
            before_update=before_update,
        )
        self.scheduler.step()
        return losses

    # -- checkpoints and logs -------------------------------------------------------------------

    def trainer_state(self) -> dict[str, Any]:
        """The ``trainer.pt`` contents (without format fields)."""
        return {
            "optimizer": self.optimizer.state_dict(),
            "scheduler": self.scheduler.state_dict(),
            "rng": capture_rng_state(),
            _DATA_STATE: self.stream.state_dict(),
            "meter": self.meter.state_dict(),
            "logger": logger_resume_state(self.logger),
            "world_size": self.context.world_size,
            "watch": self.watch.state_dict() if self.watch is not None else {},
        }

    def save(self) -> Path | None:
        """Write the checkpoint of the current step (rank 0 only)."""
        if self.checkpoints is None or not self.context.is_main:
            return None
        return self.checkpoints.save(
            self.step,
            model=self.model,
            trainer_state=self.trainer_state(),
            config={**self.description, "step": self.step, "precision": self.precision.describe()},
            variant=self.variant,
        )

    def _log(self, metrics: dict[str, float], bar: tqdm) -> None:
        if self.logger is not None:
            self.logger.log_metrics(metrics, step=self.step)
        bar.set_postfix(self.progress_postfix(metrics), refresh=False)

    def evaluate(self) -> dict[str, float]:
        """Run the watch on the current step (rank 0; ``{}`` elsewhere or without a watch)."""
        if self.watch is None or not self.context.is_main:
            return {}
        with _evaluating(self.loss, self.context.device):
            return self.watch(
                self.loss, step=self.step, logger=self.logger, precision=self.precision
            )

    # -- the loop -------------------------------------------------------------------------------

    def train(self) -> TrainSummary:
        """Run from the current step to ``config.steps`` (or ``stop_after``)."""
        cfg = self.config
        self.loss.train()
        last_metrics: dict[str, float] = {}
        watched: dict[str, float] = {}
        bar = tqdm(
            total=cfg.steps,
            initial=self.step,
            desc=self.name,
            unit="step",
            disable=not (self.context.is_main and cfg.progress),
            dynamic_ncols=True,
        )
        if self.context.is_main:
            log.info(
                "%s: steps %d -> %d, global batch %d over %d process(es), %s, %s, "
                "%.2f M parameters",
                self.name,
                self.step,
                cfg.steps,
                self.stream.global_batch_size,
                self.context.world_size,
                self.context.device,
                self.precision,
                sum(p.numel() for p in self._params) / 1e6,
            )
        tic, tic_step = time.perf_counter(), self.step
        try:
            while self.step < cfg.steps:
                step = self.step + 1
                batch = next(self.stream).to(self.context.device, non_blocking=True)
                losses = self._update(batch, step)
                self.step = step
                self.meter.update(losses)
                bar.update(1)
                if step % cfg.log_every == 0 or step == cfg.steps:
                    elapsed = max(time.perf_counter() - tic, 1e-9)
                    steps_per_s = (step - tic_step) / elapsed
                    last_metrics = {f"train/{k}": v for k, v in self.meter.compute().items()}
                    self.meter.reset()
                    last_metrics["train/lr"] = self.scheduler.get_last_lr()[0]
                    last_metrics["perf/steps_per_s"] = steps_per_s
                    if self.samples_name is not None:
                        last_metrics[f"perf/{self.samples_name}_per_s"] = (
                            steps_per_s * self.stream.global_batch_size
                        )
                    self._log(last_metrics, bar)
                    tic, tic_step = time.perf_counter(), step
                if cfg.eval_every and step % cfg.eval_every == 0:
                    started = time.perf_counter()
                    watched.update(self.evaluate())
                    tic += time.perf_counter() - started  # throughput counts training only
                if step % cfg.checkpoint_every == 0 or step == cfg.steps:
                    self.save()
                if cfg.stop_after is not None and step >= cfg.stop_after and step < cfg.steps:
                    log.warning("stopping after step %d (trainer.stop_after)", step)
                    break
        finally:
            bar.close()
            if self.logger is not None:
                self.logger.flush()
        latest = self.checkpoints.latest() if self.checkpoints is not None else None
        return TrainSummary(self.step, {**last_metrics, **watched}, latest)

    def __repr__(self) -> str:
        return f"{type(self).__name__}(step={self.step}, config={asdict(self.config)})"
