"""AdamW with decoupled weight decay and a linear warm-up + cosine learning-rate schedule."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import torch
from torch import nn

__all__ = [
    "SCHEDULES",
    "WarmupCosine",
    "gradient_step",
    "make_optimization",
    "make_optimizer",
    "make_scheduler",
    "param_groups",
]

#: Names of the learning-rate schedules after warm-up.
SCHEDULES = ("cosine", "constant")


def param_groups(module: nn.Module, weight_decay: float, *, decay_1d: bool = False) -> list[dict]:
    """Split the trainable parameters of ``module`` into a decayed and a non-decayed group.

    Matrices and convolution kernels (``ndim >= 2``) are decayed. Biases, norm gains, and
    scalars (``ndim < 2``, e.g. the composition loss's ``rho_raw``) are not, unless
    ``decay_1d`` is set. Groups keep the module's parameter order, so optimizer states line up
    across runs.
    """
    decay, no_decay = [], []
    for param in module.parameters():
        if not param.requires_grad:
            continue
        (decay if decay_1d or param.ndim >= 2 else no_decay).append(param)
    groups = [{"params": decay, "weight_decay": weight_decay}]
    if no_decay:
        groups.append({"params": no_decay, "weight_decay": 0.0})
    return groups


#: The name of the composition's correlation parameter (``CompositionLoss.rho_raw``).
_RHO_PARAMETER = "rho_raw"


def _rho_group_apart(module: nn.Module, groups: list[dict], lr: float) -> list[dict]:
    """``groups`` with the trainable ``rho_raw`` parameters moved into a last group at ``lr``."""
    rho = [
        p
        for name, p in module.named_parameters()
        if name.rsplit(".", 1)[-1] == _RHO_PARAMETER and p.requires_grad
    ]
    if not rho:
        raise ValueError(
            f"optim.rho_lr_scale is set but the model has no trainable {_RHO_PARAMETER!r} "
            "(a variant without a learned correlation); leave it at 1"
        )
    ids = {id(p) for p in rho}
    (decay,) = {g["weight_decay"] for g in groups if any(id(p) in ids for p in g["params"])}
    kept = [{**g, "params": [p for p in g["params"] if id(p) not in ids]} for g in groups]
    return [g for g in kept if g["params"]] + [{"params": rho, "weight_decay": decay, "lr": lr}]


def make_optimizer(
    module: nn.Module,
    *,
    lr: float = 1e-4,
    weight_decay: float = 1e-4,
    betas: Sequence[float] = (0.9, 0.999),
    eps: float = 1e-8,
    decay_1d: bool = False,
    rho_lr_scale: float = 1.0,
) -> torch.optim.AdamW:
    """AdamW over ``module``'s trainable parameters (paper: lr 1e-4, weight decay 1e-4).

    Args:
        module: the model, here the :class:`~dlam.objectives.DLAMLoss` (encoder, decoder, ρ).

    Keyword Args:
        lr: peak learning rate.
        weight_decay: decoupled weight decay of the ``ndim >= 2`` parameters.
        betas: Adam β1, β2.
        eps: Adam ε.
        decay_1d: also decay biases, norms and scalars.
        rho_lr_scale: the learning rate of the composition's correlation parameter ``rho_raw``
            relative to ``lr`` (a departure from the paper, which trains every parameter at one
            rate). Other than 1 it moves ``rho_raw`` out of its group into a last group of its own
            with ``lr · rho_lr_scale`` and the weight decay it had; the schedule multiplies every
            group's rate by the same factor, so the ratio holds throughout. At 1 the groups are
            those of :func:`param_groups`.
    """
    if lr <= 0:
        raise ValueError(f"optim.lr must be positive, got {lr}")
    if len(betas) != 2:
        raise ValueError(f"optim.betas must hold two values, got {list(betas)}")
    if rho_lr_scale <= 0:
        raise ValueError(f"optim.rho_lr_scale must be positive, got {rho_lr_scale}")
    groups = param_groups(module, weight_decay, decay_1d=decay_1d)
    if rho_lr_scale != 1:
        groups = _rho_group_apart(module, groups, lr * rho_lr_scale)
    return torch.optim.AdamW(
        groups,
        lr=lr,
        betas=(float(betas[0]), float(betas[1])),
        eps=eps,
    )


class WarmupCosine:
    """LR multiplier: linear warm-up to 1 over ``warmup_steps``, then cosine (or flat) to the end.

    Called with the number of scheduler steps taken so far ``s`` (0 before the first update):
    ``(s + 1) / warmup_steps`` during warm-up, then
    ``min_ratio + (1 - min_ratio) · ½ (1 + cos(π · progress))`` with progress going from 0 to 1
    between the end of warm-up and ``total_steps``.

    A plain object (not a closure) so that :class:`~torch.optim.lr_scheduler.LambdaLR` saves its
    fields in ``state_dict`` and ``torch.load(weights_only=True)`` reads them back.

    Args:
        total_steps: number of optimizer updates of the run.
        warmup_steps: warm-up length (0 disables warm-up).
        schedule: ``"cosine"`` or ``"constant"`` after warm-up.
        min_ratio: the final multiplier of the cosine.
    """

    def __init__(
        self, total_steps: int, warmup_steps: int, schedule: str = "cosine", min_ratio: float = 0.0
    ) -> None:
        if schedule not in SCHEDULES:
            raise ValueError(f"optim.schedule={schedule!r}; expected one of {SCHEDULES}")
        if total_steps < 1 or warmup_steps < 0:
            raise ValueError(
                f"need total_steps >= 1 and warmup_steps >= 0, got {total_steps}, {warmup_steps}"
            )
        if not 0 <= min_ratio <= 1:
            raise ValueError(f"optim.min_lr_ratio must lie in [0, 1], got {min_ratio}")
        self.total_steps = int(total_steps)
        self.warmup_steps = int(warmup_steps)
        self.schedule = schedule
        self.min_ratio = float(min_ratio)

    def __call__(self, step: int) -> float:
        if step < self.warmup_steps:
            return (step + 1) / self.warmup_steps
        if self.schedule == "constant":
            return 1.0
        span = max(1, self.total_steps - self.warmup_steps)
        progress = min(1.0, (step - self.warmup_steps) / span)
        return self.min_ratio + (1 - self.min_ratio) * 0.5 * (1 + math.cos(math.pi * progress))


def make_scheduler(
    optimizer: torch.optim.Optimizer,
    *,
    total_steps: int,
    warmup_steps: int = 0,
    schedule: str = "cosine",
    min_lr_ratio: float = 0.0,
) -> torch.optim.lr_scheduler.LambdaLR:
    """A :class:`~torch.optim.lr_scheduler.LambdaLR` driven by :class:`WarmupCosine`."""
    return torch.optim.lr_scheduler.LambdaLR(
        optimizer, WarmupCosine(total_steps, warmup_steps, schedule, min_lr_ratio)
    )


_OPTIMIZER_OPTIONS = ("lr", "weight_decay", "betas", "eps", "decay_1d", "rho_lr_scale")
_SCHEDULE_OPTIONS = ("warmup_steps", "schedule", "min_lr_ratio")


def make_optimization(
    module: nn.Module, cfg: Mapping[str, Any], *, total_steps: int
) -> tuple[torch.optim.AdamW, torch.optim.lr_scheduler.LambdaLR]:
    """``(optimizer, scheduler)`` from the ``optim`` config group.

    Args:
        module: the model.
        cfg: keys of :func:`make_optimizer` (``lr``, ``weight_decay``, ``betas``, ``eps``,
            ``decay_1d``, ``rho_lr_scale``) and of :func:`make_scheduler` (``warmup_steps``,
            ``schedule``, ``min_lr_ratio``).

    Keyword Args:
        total_steps: the run's optimizer updates.
    """
    unknown = sorted(set(cfg) - set(_OPTIMIZER_OPTIONS) - set(_SCHEDULE_OPTIONS))
    if unknown:
        raise ValueError(
            f"unknown optim options {unknown}; "
            f"valid: {sorted(_OPTIMIZER_OPTIONS + _SCHEDULE_OPTIONS)}"
        )
    optimizer = make_optimizer(module, **{k: cfg[k] for k in _OPTIMIZER_OPTIONS if k in cfg})
    scheduler = make_scheduler(
        optimizer,
        total_steps=total_steps,
        **{k: cfg[k] for k in _SCHEDULE_OPTIONS if k in cfg},
    )
    return optimizer, scheduler


def gradient_step(
    total: torch.Tensor,
    optimizer: torch.optim.Optimizer,
    params: Sequence[torch.Tensor] | None = None,
    *,
    max_norm: float = math.inf,
    before_update: Callable[[torch.Tensor], None] | None = None,
) -> torch.Tensor:
    """One optimiser update from a scalar loss: zero the gradients, backward, clip, update.

    The one place dlam calls ``optimizer.step()`` (the trainer and the step benchmark use it).

    Args:
        total: the scalar loss of the batch.
        optimizer: steps ``params``.
        params: whose gradient norm is clipped (default: every parameter of ``optimizer``).

    Keyword Args:
        max_norm: gradient-norm clip (``inf``: measure the norm, clip nothing).
        before_update: called with the pre-clip gradient norm after backward and before the
            update; raising there (the trainer's non-finite check) leaves the weights untouched.

    Returns:
        The gradient norm before clipping (a 0-dim tensor).
    """
    if params is None:
        params = [p for group in optimizer.param_groups for p in group["params"]]
    optimizer.zero_grad(set_to_none=True)
    total.backward()
    grad_norm = torch.nn.utils.clip_grad_norm_(params, max_norm)
    if before_update is not None:
        before_update(grad_norm)
    optimizer.step()
    return grad_norm
