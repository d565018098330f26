"""Is the latent informative? z ablations, norms, active dimensions, references, verdict.

A decoder that copies its source scores high PSNR on mostly static robot video while the latent
carries nothing, and an exactly-zero latent satisfies composition and reversal
(``R_sym(0, 0) = 0``).
These diagnostics make that failure visible next to the headline numbers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import torch

from dlam.eval.latents import WindowLatents
from dlam.eval.spans import COPY_SOURCE, ReconstructionSweep, relation_residuals
from dlam.eval.stats import summarize
from dlam.modules.operators import CompositionOperator
from dlam.objectives.prior import gaussian_kl

__all__ = [
    "CollapseThresholds",
    "active_dimensions",
    "collapse_verdict",
    "constant_latent_reference",
    "informativeness_report",
    "latent_norms",
]


@dataclass
class CollapseThresholds:
    """When the latent counts as uninformative.

    Attributes:
        min_zero_gap_db: PSNR(true z) − PSNR(z = 0), averaged over the reconstruction spans, below
            which the decoder is said to ignore z.
        min_shuffled_gap_db: the same against z of another window; below it the latent is not
            window-specific (a warning, not a collapse).
        min_rms: RMS of the mean per element below which the mean has collapsed.
        kl_threshold: nats; a dimension is active when its mean KL to N(0, 1) exceeds this
            (distributional variants).
        var_threshold: a dimension is active when the variance of its mean across held-out
            transitions exceeds this (point variants; also reported for distributional ones).
    """

    min_zero_gap_db: float = 0.5
    min_shuffled_gap_db: float = 0.5
    min_rms: float = 1e-3
    kl_threshold: float = 0.01
    var_threshold: float = 0.01


def constant_latent_reference(
    spans: list[int], *, operator: CompositionOperator
) -> dict[str, list[float]]:
    """What a constant latent (``z(i → j) = c`` for every pair, ``c ≠ 0``) scores on each residual.

    Computed by running the residuals themselves on ``c = 1``; in closed form
    ``r_comp = 2(√h − 1)/(√h + 1)`` and ``r_rev = 2``; ``r_comp_operator`` is 0 at ``h = 1`` and
    ``2(h − 1)/(h + 1)`` for the additive operator. An exactly-zero latent scores 0 on all three.

    Args:
        spans: spans h in segments.

    Keyword Args:
        operator: the model's pairwise operator.

    Returns:
        ``{"r_comp", "r_rev", "r_comp_operator"}``, one value per span.
    """
    out: dict[str, list[float]] = {}
    for h in spans:
        one = torch.ones(1, 1, 1)
        values = relation_residuals(one, torch.ones(1, h, 1, 1), one, operator=operator)
        for name, value in values.items():
            out.setdefault(name, []).append(float(value))
    return out


def _forward_adjacent(latents: WindowLatents) -> tuple[torch.Tensor, torch.Tensor | None]:
    """The held-out k-gap transitions, flattened: loc, log_var ``[W * n, K, d]``."""
    loc, log_var = latents.chain(latents.num_segments)
    return loc.flatten(0, 1), None if log_var is None else log_var.flatten(0, 1)


def latent_norms(latents: WindowLatents) -> dict[str, Any]:
    """Size of the means of the held-out k-gap transitions.

    Returns:
        ``mean_norm`` (‖μ‖_F over K·d, averaged over transitions), ``mean_norm_std``,
        ``mean_norm_per_token`` (‖μ_k‖ over d, one per token slot), ``rms_per_element``.
    """
    loc, _ = _forward_adjacent(latents)
    norms = loc.flatten(1).norm(dim=-1)
    return {
        "mean_norm": float(norms.mean()),
        "mean_norm_std": float(norms.std()) if norms.numel() > 1 else 0.0,
        "mean_norm_per_token": loc.norm(dim=-1).mean(0).tolist(),
        "rms_per_element": float(loc.pow(2).mean().sqrt()),
    }


def active_dimensions(
    latents: WindowLatents, *, distributional: bool, thresholds: CollapseThresholds
) -> dict[str, Any]:
    """Fraction of the K·d latent dimensions that carry information over held-out transitions.

    Distributional variants use the mean KL to N(0, 1) per dimension (> ``kl_threshold`` nats);
    point variants use the variance of the mean across transitions (> ``var_threshold``; the
    active-units measure). Both are reported when available; ``active_fraction`` is the primary.

    Returns:
        ``active_fraction``, ``active_measure`` (in words), ``active_fraction_var``,
        ``active_fraction_kl`` (None for point variants), ``mean_kl_per_dim`` (None likewise).
    """
    loc, log_var = _forward_adjacent(latents)
    flat = loc.flatten(1)
    variance = flat.var(0) if flat.shape[0] > 1 else torch.zeros(flat.shape[1])
    fraction_var = float((variance > thresholds.var_threshold).float().mean())
    out: dict[str, Any] = {
        "active_fraction_var": fraction_var,
        "active_fraction_kl": None,
        "mean_kl_per_dim": None,
    }
    if distributional and log_var is not None:
        kl = gaussian_kl(loc, log_var).flatten(1).mean(0)
        out["active_fraction_kl"] = float((kl > thresholds.kl_threshold).float().mean())
        out["mean_kl_per_dim"] = float(kl.mean())
        out["active_fraction"] = out["active_fraction_kl"]
        out["active_measure"] = f"mean KL to N(0, 1) > {thresholds.kl_threshold} nats"
    else:
        out["active_fraction"] = fraction_var
        out["active_measure"] = (
            f"variance of the point embedding across transitions > {thresholds.var_threshold}"
        )
    return out


def _span_mean(values: torch.Tensor) -> float:
    """Mean over windows and spans of a ``[W, H]`` tensor, skipping NaNs."""
    return float(values.nanmean()) if (~values.isnan()).any() else math.nan


def collapse_verdict(
    *,
    zero_gap_db: float,
    shuffled_gap_db: float,
    rms: float,
    active_fraction: float,
    direct_gain_db: float,
    thresholds: CollapseThresholds,
    active_measure: str | None = None,
) -> dict[str, Any]:
    """The collapse flag with its reasons in words.

    Keyword Args:
        zero_gap_db: PSNR(true z) − PSNR(z = 0), dB, mean over spans.
        shuffled_gap_db: PSNR(true z) − PSNR(z of another window), dB.
        rms: RMS of the mean per element.
        active_fraction: the primary active fraction.
        direct_gain_db: direct PSNR minus copy-source PSNR, dB, mean over spans.
        thresholds: the limits.
        active_measure: the rule ``active_fraction`` counts (e.g. "mean KL to N(0, 1) > 0.01
            nats"), named in the warning when no dimension passes it.

    Returns:
        ``collapsed`` (bool), ``reasons`` (why it collapsed), ``warnings`` (failures that are not
        a collapse, e.g. not beating copy-source), ``beats_copy_source`` and ``verdict`` (one
        sentence).
    """
    reasons, warnings = [], []
    if not zero_gap_db >= thresholds.min_zero_gap_db:
        reasons.append(
            f"decoding with z = 0 is within {zero_gap_db:.2f} dB of decoding with the true z "
            f"(threshold {thresholds.min_zero_gap_db} dB): the decoder ignores the latent"
        )
    if not rms >= thresholds.min_rms:
        reasons.append(
            f"the latent mean has collapsed: RMS per element {rms:.2e} < {thresholds.min_rms:g}"
        )
    if not active_fraction > 0:
        # The activity thresholds are absolute (variance or KL per dimension), so a small but
        # informative latent can pass none of them: the decode gaps decide collapse, this warns.
        measure = f" ({active_measure})" if active_measure else ""
        warnings.append(
            f"no latent dimension passes the absolute activity threshold{measure}; a small but "
            "informative latent can pass none, the decode gaps above decide collapse"
        )
    if not shuffled_gap_db >= thresholds.min_shuffled_gap_db:
        warnings.append(
            f"z taken from another window decodes within {shuffled_gap_db:.2f} dB of the true z: "
            "the latent is barely specific to its transition"
        )
    beats_copy = direct_gain_db > 0
    if not beats_copy:
        warnings.append(
            f"direct reconstruction does not beat copy-source (gain {direct_gain_db:+.2f} dB)"
        )
    if reasons:
        verdict = "COLLAPSED: the latent is uninformative — " + "; ".join(reasons) + "."
        if warnings:
            verdict += " Also: " + "; ".join(warnings) + "."
    elif warnings:
        verdict = "Not collapsed, but: " + "; ".join(warnings) + "."
    else:
        verdict = (
            f"Informative: the true z beats z = 0 by {zero_gap_db:.2f} dB and another window's z "
            f"by {shuffled_gap_db:.2f} dB, and direct reconstruction beats copy-source by "
            f"{direct_gain_db:.2f} dB."
        )
    return {
        "collapsed": bool(reasons),
        "reasons": reasons,
        "warnings": warnings,
        "beats_copy_source": beats_copy,
        "verdict": verdict,
    }


def informativeness_report(
    sweep: ReconstructionSweep,
    latents: WindowLatents,
    relations: dict[str, torch.Tensor],
    relation_spans: list[int],
    *,
    operator: CompositionOperator,
    distributional: bool,
    thresholds: CollapseThresholds | None = None,
) -> dict[str, Any]:
    """The ``"informativeness"`` entry of ``metrics.json``.

    Args:
        sweep: a reconstruction sweep with the conditions ``direct``, ``cumulative``, ``zero``
            and ``shuffled`` (plus copy-source).
        latents: the encoded windows.
        relations: :func:`~dlam.eval.spans.relation_sweep` output (with the shuffled entries).
        relation_spans: the spans of ``relations``.

    Keyword Args:
        operator: the model's pairwise operator (for the constant-latent reference).
        distributional: whether the variant has log-variances (selects the active measure).
        thresholds: collapse limits; defaults to :class:`CollapseThresholds`.

    Returns:
        A JSON-ready dict: per-span PSNR summaries of true / zero / shuffled z and their gaps,
        change-region PSNR next to copy-source, norms, active dimensions, measured residuals next
        to the constant-latent and shuffled-window references, and the verdict.
    """
    thresholds = thresholds or CollapseThresholds()
    m = sweep.metrics
    missing = {"direct", "cumulative", "zero", "shuffled", COPY_SOURCE} - set(m)
    if missing:
        raise KeyError(f"the sweep lacks the conditions {sorted(missing)}")
    zero_gap = m["direct"]["psnr"] - m["zero"]["psnr"]
    shuffled_gap = m["direct"]["psnr"] - m["shuffled"]["psnr"]
    direct_gain = m["direct"]["psnr"] - m[COPY_SOURCE]["psnr"]
    norms = latent_norms(latents)
    active = active_dimensions(latents, distributional=distributional, thresholds=thresholds)
    verdict = collapse_verdict(
        zero_gap_db=_span_mean(zero_gap),
        shuffled_gap_db=_span_mean(shuffled_gap),
        rms=norms["rms_per_element"],
        active_fraction=active["active_fraction"],
        direct_gain_db=_span_mean(direct_gain),
        thresholds=thresholds,
        active_measure=active["active_measure"],
    )
    return {
        "spans": list(sweep.spans),
        "psnr_true_z": summarize(m["direct"]["psnr"]),
        "psnr_zero_z": summarize(m["zero"]["psnr"]),
        "psnr_shuffled_z": summarize(m["shuffled"]["psnr"]),
        "gap_zero_db": summarize(zero_gap),
        "gap_shuffled_db": summarize(shuffled_gap),
        "gap_zero_db_mean": _span_mean(zero_gap),
        "gap_shuffled_db_mean": _span_mean(shuffled_gap),
        "change_psnr": {
            name: summarize(m[key]["change_psnr"])
            for name, key in (
                ("true_z", "direct"),
                ("cumulative", "cumulative"),
                ("zero_z", "zero"),
                ("copy_source", COPY_SOURCE),
            )
        },
        **norms,
        **active,
        "residual_references": {
            "spans": list(relation_spans),
            "measured": {
                name: summarize(relations[name])["mean"]
                for name in ("r_comp", "r_rev", "r_comp_operator")
            },
            "constant_latent": constant_latent_reference(relation_spans, operator=operator),
            "shuffled_window": {
                "r_comp": summarize(relations["r_comp_shuffled"])["mean"],
                "r_rev": summarize(relations["r_rev_shuffled"])["mean"],
            },
            "zero_latent": "0 on every residual (R_sym(0, 0) = 0 / ε): read it with mean_norm",
        },
        "thresholds": vars(thresholds).copy(),
        **verdict,
    }
