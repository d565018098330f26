"""Pure operators on diagonal-Gaussian transitions (DESIGN §4).

All functions are element-wise over ``[..., K, d]`` tensors and run in float32 whatever the
autocast state, because log-variances and square roots are where bf16 loses precision.
"""

from __future__ import annotations

import math
from typing import Literal

import torch

__all__ = [
    "CompositionOperator",
    "compose_additive",
    "compose_gaussians",
    "compose_sequence",
    "reverse_gaussian",
]

CompositionOperator = Literal["normalized", "additive"]
_SQRT2 = math.sqrt(2.0)


def compose_gaussians(
    loc_ab: torch.Tensor,
    log_var_ab: torch.Tensor,
    loc_bc: torch.Tensor,
    log_var_bc: torch.Tensor,
    rho: torch.Tensor | float,
) -> tuple[torch.Tensor, torch.Tensor]:
    """Normalized composition of two adjacent Gaussian transitions.

    ``μ̄ = (μ_ab + μ_bc) / √2``, ``σ̄² = (σ_ab² + σ_bc²) / 2 + ρ σ_ab σ_bc``, ``ℓ̄ = log σ̄²``
    (not clipped). With ``ρ = 0`` and two standard-normal inputs the result is standard normal.

    Args:
        loc_ab, log_var_ab: mean and log-variance of a→b, ``[..., K, d]``.
        loc_bc, log_var_bc: mean and log-variance of b→c, ``[..., K, d]``.
        rho: the shared correlation, a scalar in (-1, 1) (tensor or float).

    Returns:
        ``(loc, log_var)`` of the composed a⇝c transition, ``[..., K, d]``, float32.
    """
    with torch.autocast(device_type=loc_ab.device.type, enabled=False):
        loc_ab, loc_bc = loc_ab.float(), loc_bc.float()
        log_var_ab, log_var_bc = log_var_ab.float(), log_var_bc.float()
        loc = (loc_ab + loc_bc) / _SQRT2
        sigma_prod = torch.exp(0.5 * (log_var_ab + log_var_bc))
        var = 0.5 * (log_var_ab.exp() + log_var_bc.exp()) + rho * sigma_prod
        return loc, var.log()


def reverse_gaussian(loc: torch.Tensor, log_var: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Reversal ``R[N(μ, σ²)] = N(−μ, σ²)``: negate the mean, keep the variance.

    Shape:
        ``[..., K, d]`` in and out.
    """
    return -loc, log_var


def compose_additive(loc_ab: torch.Tensor, loc_bc: torch.Tensor) -> torch.Tensor:
    """Additive composition of point transitions (the ALAM release): ``z_ac = z_ab + z_bc``."""
    return loc_ab + loc_bc


def compose_sequence(
    loc: torch.Tensor,
    log_var: torch.Tensor | None = None,
    *,
    operator: CompositionOperator = "normalized",
    rho: torch.Tensor | float = 0.0,
    dim: int = 1,
) -> tuple[torch.Tensor, torch.Tensor | None]:
    """Compose a chain of adjacent transitions left to right with the model's pairwise operator.

    This is the cumulative path of the evaluation: ``((z_1 ∘ z_2) ∘ z_3) ∘ …``. The normalized
    operator is pairwise, not associative, so the order matters and is fixed left to right.

    Args:
        loc: means ``[B, h, K, d]`` (the chain along ``dim``).
        log_var: log-variances of the same shape (normalized operator only; ``None`` for points).

    Keyword Args:
        operator: ``"normalized"`` (DLAM variants) or ``"additive"`` (``lam``, ``alam``).
        rho: shared correlation used for the variance of the normalized operator.
        dim: the chain dimension. Defaults to 1.

    Returns:
        ``(loc, log_var)`` of the composed transition ``[B, K, d]`` (``log_var`` is ``None`` when
        no log-variance was given).
    """
    locs = loc.unbind(dim)
    log_vars = log_var.unbind(dim) if log_var is not None else None
    out_loc = locs[0]
    out_log_var = log_vars[0] if log_vars is not None else None
    for i in range(1, len(locs)):
        if operator == "additive":
            out_loc = compose_additive(out_loc, locs[i])
        elif operator == "normalized":
            if log_vars is None:
                out_loc = (out_loc + locs[i]) / _SQRT2
            else:
                out_loc, out_log_var = compose_gaussians(
                    out_loc, out_log_var, locs[i], log_vars[i], rho
                )
        else:
            raise ValueError(f"operator={operator!r}; expected 'normalized' or 'additive'")
    return out_loc, out_log_var
