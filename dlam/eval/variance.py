"""Variance report: per-dimension σ statistics of the held-out posteriors, ρ, and how well the
normalized operator's composed variance matches the directly encoded one."""

from __future__ import annotations

from typing import Any

import torch

from dlam.eval.latents import WindowLatents
from dlam.eval.uncertainty import uncertainty_report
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
    true_uncertainty: torch.Tensor | None = None,
    displacement: torch.Tensor | None = None,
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
        true_uncertainty: ``[W]`` the windows' known uncertainty (synthetic videos with a level,
            :func:`~dlam.data.synthetic.make_uncertain_translation_video`), or ``None``.
        displacement: ``[W, n', 2]`` the windows' known k-gap displacements (``n' ≥ n``), read
            only with ``true_uncertainty``.

    Returns:
        ``status`` (``"ok"``, ``"fixed"``, ``"skipped"``), ``note``, ``rho`` and, when ok,
        ``sigma`` (``mean``, ``std_across_dims``, ``min``, ``max``, ``median`` of the per-dimension
        mean σ, and ``std_across_transitions``: each dimension's standard deviation of σ over the
        transitions, averaged over the dimensions), ``log_var_mean``,
        ``log_var_std_across_transitions`` (the same spread of ℓ), ``fraction_at_lower_bound``,
        ``fraction_at_upper_bound``,
        ``log_var_bounds``, and ``composition_log_var_gap`` (mean |ℓ_direct − ℓ_composed| per span,
        with the model's ρ and with ρ = 0), ``reversal_log_var_gap`` (``mean_abs``: mean
        |ℓ(a → a + hk) − ℓ(a + hk → a)| per span; reversal keeps the variance). With
        ``true_uncertainty`` (also when fixed, σ ≡ 1):
        ``true_uncertainty_spearman`` (Spearman's rank correlation, ties averaged, of each window's
        σ, the mean of exp(ℓ/2) over its k-gap transitions, tokens and dimensions, with its true
        uncertainty; NaN when undefined, e.g. for a constant σ), ``sigma_by_level`` (columns
        ``level``, ``sigma_mean``, ``sigma_std``, ``num_windows``), ``sigma_displacement_spearman``
        (the same σ against the window's mean displacement length, when ``displacement`` is
        given) and ``true_uncertainty_note``.
    """
    out: dict[str, Any] = {"rho": rho}
    if not variant.distributional or latents.log_var is None:
        return {**out, "status": "skipped", "note": "point-valued variant: no σ to report"}
    n = latents.num_segments
    if displacement is not None:
        displacement = displacement[:, :n]
    if variant.head == "fixed_sigma":
        out.update(status="fixed", note="σ ≡ 1 by construction (fixed-σ head)")
        if true_uncertainty is not None:
            ones = torch.ones(true_uncertainty.shape[0])
            out.update(_truth_entries(ones, true_uncertainty, displacement))
        return out
    loc, log_var = latents.chain(n)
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
    # reversal keeps the variance: ℓ(a → a + hk) against ℓ(a + hk → a)
    out["reversal_log_var_gap"] = {
        "spans": list(spans),
        "mean_abs": [
            float((latents.pair(0, h)[1] - latents.pair(h, 0)[1]).abs().mean()) for h in spans
        ],
    }
    if true_uncertainty is not None:
        window_sigma = (0.5 * log_var).exp().flatten(1).mean(1)  # [W]
        out.update(_truth_entries(window_sigma, true_uncertainty, displacement))
    return out


def _truth_entries(
    window_sigma: torch.Tensor, truth: torch.Tensor, displacement: torch.Tensor | None
) -> dict[str, Any]:
    return {
        **uncertainty_report(window_sigma, truth, displacement=displacement),
        "true_uncertainty_note": (
            "per window: σ = mean of exp(ℓ/2) over its k-gap transitions, tokens and dims, ranked "
            "against the video's known level (Spearman, ties averaged)"
        ),
    }
