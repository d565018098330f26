"""Did σ and ρ move from their initial values? The rule the pages and the headline apply.

Claims that concern DLAM's learned variance or its ρ (full DLAM against ``dlam_mean_only`` and
against ``dlam_rho0``) read "not testable here" when DLAM's σ or ρ did not move from its initial
value (σ = 1, ρ = 0): the rule is :func:`variance_moved` and :func:`rho_moved`, in words
:data:`NOT_MOVED_RULE`.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from dlam.eval.results.store import Benchmark, is_finite

__all__ = [
    "LOG_VAR_SPREAD_TOLERANCE",
    "NOT_MOVED_RULE",
    "RHO_TOLERANCE",
    "SIGMA_DIMS_SPREAD_TOLERANCE",
    "SIGMA_MEAN_TOLERANCE",
    "moved",
    "rho_moved",
    "variance_moved",
]

#: σ starts at 1 (ℓ = 0): it has not moved while its mean is within this of 1 ...
SIGMA_MEAN_TOLERANCE = 0.05
#: ... and its spread is below this: the spread of ℓ = log σ² over the held-out transitions
#: (per dimension, averaged) where the report measured it ...
LOG_VAR_SPREAD_TOLERANCE = 0.1
#: ... else the spread of the per-dimension mean σ across the K·d dimensions.
SIGMA_DIMS_SPREAD_TOLERANCE = 0.05
#: ρ starts at 0: it has not moved while its magnitude is below this.
RHO_TOLERANCE = 0.05
#: The rule of :func:`variance_moved` and :func:`rho_moved`, in words (the pages print it).
NOT_MOVED_RULE = (
    f"σ counts as not moved from its initial value 1 when |mean σ − 1| < {SIGMA_MEAN_TOLERANCE:g} "
    f"and its spread is small: the spread of the log-variance over the held-out transitions "
    f"below {LOG_VAR_SPREAD_TOLERANCE:g} where it was measured, else the spread of σ across the "
    f"K·d dimensions below {SIGMA_DIMS_SPREAD_TOLERANCE:g}; ρ counts as not moved from 0 when "
    f"|ρ| < {RHO_TOLERANCE:g} (both on the seed means)"
)


def variance_moved(fields: Mapping[str, Any]) -> bool | None:
    """Whether σ moved from its initial value 1, by :data:`NOT_MOVED_RULE`.

    Args:
        fields: a variant's values by :data:`VARIANT_FIELDS` name (``sigma_mean``,
            ``log_var_std_across_transitions``, ``sigma_std_across_dims``; ``None``: not
            measured).

    Returns:
        ``None`` when σ or both spreads were not measured (a point or fixed-σ variant).
    """
    sigma = fields.get("sigma_mean")
    spread = fields.get("log_var_std_across_transitions")
    tolerance = LOG_VAR_SPREAD_TOLERANCE
    if not is_finite(spread):
        spread, tolerance = fields.get("sigma_std_across_dims"), SIGMA_DIMS_SPREAD_TOLERANCE
    if not is_finite(sigma) or not is_finite(spread):
        return None
    return not (abs(sigma - 1.0) < SIGMA_MEAN_TOLERANCE and spread < tolerance)


def rho_moved(fields: Mapping[str, Any]) -> bool | None:
    """Whether ρ moved from its initial value 0 (``|ρ| ≥`` :data:`RHO_TOLERANCE`); ``None``
    when not measured."""
    rho = fields.get("rho")
    return abs(rho) >= RHO_TOLERANCE if is_finite(rho) else None


def moved(bench: Benchmark) -> dict[str, bool | None]:
    """Whether the full DLAM's σ and ρ moved from their initial values (``{"variance": ...,
    "rho": ...}``, :func:`variance_moved` and :func:`rho_moved` of its seed means; ``None``: no
    dlam variant or not measured)."""
    if "dlam" not in bench.variants:
        return {"variance": None, "rho": None}
    fields = bench.field_means("dlam")
    return {"variance": variance_moved(fields), "rho": rho_moved(fields)}
