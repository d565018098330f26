"""Variance report: per-dimension σ statistics of the held-out posteriors, ρ, and how well the
normalized operator's composed variance matches the directly encoded one."""

from __future__ import annotations

from typing import Any

from dlam.eval.latents import WindowLatents
from dlam.modules.operators import compose_sequence
from dlam.variants import VariantSpec

__all__ = ["variance_report"]


def variance_report(
    latents: WindowLatents,
    *,
    variant: VariantSpec,
    rho: float,
    bounds: tuple[float, float] | None,
    spans: list[int],
    bound_tolerance: float = 0.1,
) -> dict[str, Any]:
    """The ``"variance"`` entry of ``metrics.json``.

    σ statistics use the held-out k-gap transitions ``[W * n, K * d]``: each dimension's σ is
    averaged over transitions, then described across the K·d dimensions.

    Args:
        latents: the encoded windows.

    Keyword Args:
        variant: the variant (point variants are skipped, fixed-σ ones reported as such).
        rho: the model's ρ.
        bounds: the head's ``(ℓ_min, ℓ_max)`` clip, or ``None`` when unknown.
        spans: spans h (segments) for the composed-vs-direct log-variance gap.
        bound_tolerance: an entry counts as "at a bound" within this distance of ℓ_min / ℓ_max.
            Defaults to 0.1.

    Returns:
        ``status`` (``"ok"``, ``"fixed"``, ``"skipped"``), ``note``, ``rho`` and, when ok,
        ``sigma`` (``mean``, ``std_across_dims``, ``min``, ``max``, ``median`` of the per-dimension
        mean σ, and ``std_across_transitions``: each dimension's standard deviation of σ over the
        transitions, averaged over the dimensions), ``log_var_mean``,
        ``log_var_std_across_transitions`` (the same spread of ℓ), ``fraction_at_lower_bound``,
        ``fraction_at_upper_bound``,
        ``log_var_bounds``, and ``composition_log_var_gap`` (mean |ℓ_direct − ℓ_composed| per span,
        with the model's ρ and with ρ = 0).
    """
    out: dict[str, Any] = {"rho": rho}
    if not variant.distributional or latents.log_var is None:
        return {**out, "status": "skipped", "note": "point-valued variant: no σ to report"}
    if variant.head == "fixed_sigma":
        return {**out, "status": "fixed", "note": "σ ≡ 1 by construction (fixed-σ head)"}
    loc, log_var = latents.chain(latents.num_segments)
    flat = log_var.flatten(0, 1).flatten(1)
    per_transition = (0.5 * flat).exp()
    sigma = per_transition.mean(0)
    # whether σ follows the transition: each dimension's spread over the transitions, averaged
    # over the dimensions (0 when every transition gets the same variance)
    spread = per_transition.std(0).mean() if flat.shape[0] > 1 else per_transition.new_zeros(())
    log_var_spread = flat.std(0).mean() if flat.shape[0] > 1 else flat.new_zeros(())
    out.update(
        status="ok",
        note="σ = exp(ℓ/2) of the held-out k-gap transitions; per-dimension means across K·d",
        sigma={
            "mean": float(sigma.mean()),
            "std_across_dims": float(sigma.std()) if sigma.numel() > 1 else 0.0,
            "min": float(sigma.min()),
            "max": float(sigma.max()),
            "median": float(sigma.median()),
            "std_across_transitions": float(spread),
        },
        log_var_mean=float(flat.mean()),
        log_var_std_across_transitions=float(log_var_spread),
        log_var_bounds=list(bounds) if bounds else None,
    )
    if bounds is not None:
        out["fraction_at_lower_bound"] = float((flat <= bounds[0] + bound_tolerance).float().mean())
        out["fraction_at_upper_bound"] = float((flat >= bounds[1] - bound_tolerance).float().mean())
    gaps: dict[str, list[float]] = {"model_rho": [], "rho_0": []}
    for h in spans:
        chain_loc, chain_log_var = latents.chain(h)
        direct = latents.pair(0, h)[1]
        for name, r in (("model_rho", rho), ("rho_0", 0.0)):
            composed = compose_sequence(chain_loc, chain_log_var, operator="normalized", rho=r)[1]
            gaps[name].append(float((composed - direct).abs().mean()))
    out["composition_log_var_gap"] = {"spans": list(spans), **gaps}
    return out
