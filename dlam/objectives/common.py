"""Shared helpers of the pretraining losses: the posterior discrepancy and key checks."""

from __future__ import annotations

from dataclasses import dataclass

import torch
from tensordict import TensorDict, TensorDictBase
from tensordict.utils import NestedKey

from dlam.keys import loc_key, log_var_key

__all__ = [
    "REDUCTIONS",
    "TripletPosteriorKeys",
    "check_finite_losses",
    "check_reduction",
    "check_relation_reduction",
    "get_checked",
    "posterior_discrepancy",
    "reduce_per_sample",
    "relation_loss_value",
    "scale_invariant_discrepancy",
]

#: The ``reduction`` values of the pretraining losses (TorchRL's).
REDUCTIONS: tuple[str, ...] = ("mean", "sum", "none")


def check_reduction(reduction: str, loss_name: str) -> str:
    """``reduction`` if it is one of :data:`REDUCTIONS`, else a ``ValueError`` naming the loss."""
    if reduction not in REDUCTIONS:
        raise ValueError(f"{loss_name}: reduction={reduction!r}; expected one of {REDUCTIONS}")
    return reduction


def reduce_per_sample(values: torch.Tensor, reduction: str) -> torch.Tensor:
    """Per-example values ``[B]`` → their mean or sum (scalars), or themselves (``"none"``)."""
    if reduction == "mean":
        return values.mean()
    if reduction == "sum":
        return values.sum()
    return values


@dataclass
class TripletPosteriorKeys:
    """Keys of the three forward posteriors ``[B, K, d]`` (a base of the losses' key dataclasses).

    Attributes:
        loc_ab, log_var_ab, loc_bc, log_var_bc, loc_ac, log_var_ac (NestedKey): default to
            ``("latent", <pair>, "loc" | "log_var")``.
    """

    loc_ab: NestedKey = loc_key("ab")
    log_var_ab: NestedKey = log_var_key("ab")
    loc_bc: NestedKey = loc_key("bc")
    log_var_bc: NestedKey = log_var_key("bc")
    loc_ac: NestedKey = loc_key("ac")
    log_var_ac: NestedKey = log_var_key("ac")


def get_checked(tensordict: TensorDictBase, key: NestedKey, loss_name: str) -> torch.Tensor:
    """``tensordict[key]`` with an error that names the loss and the missing key."""
    value = tensordict.get(key, default=None)
    if value is None:
        raise KeyError(
            f"{loss_name} needs the key {key!r}, which the input does not hold; "
            f"set it with {loss_name}.set_keys(...) or produce it upstream"
        )
    return value


def _check_same_shape(names: tuple[str, ...], *tensors: torch.Tensor) -> None:
    shapes = {tuple(t.shape) for t in tensors}
    if len(shapes) > 1:
        listing = ", ".join(f"{n}: {tuple(t.shape)}" for n, t in zip(names, tensors, strict=True))
        raise ValueError(f"mismatched posterior shapes (K or d differ between pairs): {listing}")


def posterior_discrepancy(
    loc: torch.Tensor,
    log_var: torch.Tensor,
    other_loc: torch.Tensor,
    other_log_var: torch.Tensor,
    *,
    log_var_weight: float,
    names: tuple[str, str] = ("q", "q'"),
) -> torch.Tensor:
    """``D(q, q') = (‖μ − μ'‖²_F + λ_ℓ ‖ℓ − ℓ'‖²_F) / (K d)`` per example.

    Args:
        loc, log_var: the first posterior ``[B, K, d]``.
        other_loc, other_log_var: the second posterior ``[B, K, d]``.

    Keyword Args:
        log_var_weight: λ_ℓ.
        names: the two posteriors' names, used in shape errors.

    Returns:
        ``[B]`` float32.
    """
    _check_same_shape(
        (f"{names[0]}.loc", f"{names[0]}.log_var", f"{names[1]}.loc", f"{names[1]}.log_var"),
        loc,
        log_var,
        other_loc,
        other_log_var,
    )
    mean_term = (loc.float() - other_loc.float()).pow(2).flatten(1).mean(-1)
    if log_var_weight == 0:
        return mean_term
    log_var_term = (log_var.float() - other_log_var.float()).pow(2).flatten(1).mean(-1)
    return mean_term + log_var_weight * log_var_term


def scale_invariant_discrepancy(
    loc: torch.Tensor,
    log_var: torch.Tensor,
    other_loc: torch.Tensor,
    other_log_var: torch.Tensor,
    *,
    log_var_weight: float,
    eps: float = 1e-8,
) -> torch.Tensor:
    """D over a batch with its mean term measured relative to the size of the means.

    ``Σ_b ‖μ_b − μ'_b‖² / (Σ_b ½(‖μ_b‖² + ‖μ'_b‖²) + ε) + λ_ℓ · mean_b ‖ℓ_b − ℓ'_b‖² / (K d)``.

    Rescaling both means by a common factor leaves the mean term unchanged, so, unlike
    :func:`posterior_discrepancy`, it cannot be satisfied by shrinking the latent towards 0 (the
    collapse seen at CPU scale: a latent near 0 meets both relations while the decoder copies the
    source); 0 when ``μ = μ'``, 4 when ``μ' = −μ``. A departure from the paper.

    Args:
        loc, log_var, other_loc, other_log_var: two posteriors ``[B, K, d]`` (shapes are
            checked by :func:`posterior_discrepancy`, which callers run first).

    Keyword Args:
        log_var_weight: λ_ℓ.
        eps: ε.

    Returns:
        A float32 scalar.
    """
    loc, other_loc = loc.float(), other_loc.float()
    error = (loc - other_loc).pow(2).sum()
    size = 0.5 * (loc.pow(2).sum() + other_loc.pow(2).sum())
    mean_term = error / (size + eps)
    if log_var_weight == 0:
        return mean_term
    log_var_term = (log_var.float() - other_log_var.float()).pow(2).flatten(1).mean(-1).mean()
    return mean_term + log_var_weight * log_var_term


def check_relation_reduction(reduction: str, scale_invariant: bool, loss_name: str) -> str:
    """``reduction`` checked for a relation loss (``"none"`` is refused when scale-invariant)."""
    check_reduction(reduction, loss_name)
    if scale_invariant and reduction == "none":
        raise ValueError(
            f"{loss_name}: the scale-invariant discrepancy is one ratio over the batch; "
            "reduction='none' has no per-example value for it (use 'mean' or 'sum')"
        )
    return reduction


def relation_loss_value(
    per_example: torch.Tensor,
    discrepancy: torch.Tensor,
    posteriors: tuple[torch.Tensor, ...],
    *,
    log_var_weight: float,
    scale_invariant: bool,
    reduction: str,
) -> torch.Tensor:
    """The reduced relation loss: D per example ``[B]`` (its mean is ``discrepancy``) or the
    scale-invariant batch value (times B for ``"sum"``)."""
    if scale_invariant:
        value = scale_invariant_discrepancy(*posteriors, log_var_weight=log_var_weight)
        return value * per_example.shape[0] if reduction == "sum" else value
    if reduction == "mean":
        return discrepancy
    return reduce_per_sample(per_example, reduction)


def check_finite_losses(losses: TensorDict, *, step: int | None = None) -> None:
    """Raise ``FloatingPointError`` naming the step and every non-finite entry of ``losses``."""
    bad = [
        f"{key}={value.item() if value.numel() == 1 else 'tensor'}"
        for key, value in losses.items(include_nested=True, leaves_only=True)
        if isinstance(value, torch.Tensor)
        and value.is_floating_point()
        and not torch.isfinite(value).all()
    ]
    if bad:
        where = f"at step {step}" if step is not None else ""
        raise FloatingPointError(f"non-finite loss {where}: {', '.join(bad)}")
