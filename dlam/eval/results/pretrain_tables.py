"""The tables of a pretraining benchmark's section, across seeds: informativeness, the gap by
span, σ and ρ, relation residuals, reconstruction, the ablation layout, cost."""

from __future__ import annotations

import math
import statistics
from collections.abc import Callable
from typing import Any

from dlam.eval.results.cells import (
    RECONSTRUCTION_BAND,
    band_value,
    by_thread_count,
    info_value,
    seed_cell,
    thread_count_cell,
    threads_cell,
)
from dlam.eval.results.store import ABLATION_VARIANTS, VARIANT_FIELDS, Benchmark, Metrics
from dlam.eval.results.variance_rule import rho_moved, variance_moved
from dlam.eval.stats import band_mean
from dlam.eval.tables import fmt, markdown_table

__all__ = [
    "NOT_MEASURED",
    "ablation_table",
    "cost_table",
    "gap_by_span_table",
    "informativeness_table",
    "reconstruction_table",
    "relations_table",
    "unknown_wall_runs",
    "variance_table",
]

#: What an unmeasured value reads in the tables.
NOT_MEASURED = "n/a (not measured)"


def _mean_list(values: list[Any]) -> float:
    finite = [v for v in values if isinstance(v, int | float) and math.isfinite(v)]
    return statistics.fmean(finite) if finite else math.nan


def _change_psnr(which: str) -> Callable[[Metrics], float]:
    return lambda m: _mean_list(m["informativeness"]["change_psnr"][which]["mean"])


def _probe_r2(m: Metrics) -> float | None:
    probe = m["action_probe"]
    return probe.get("r2_mean") if probe.get("status") == "ok" else None


def _constant_r_rev(m: Metrics, band: str) -> float:
    ref = m["informativeness"]["residual_references"]
    lo, hi = m["settings"]["bands"][band]
    return band_mean(ref["constant_latent"]["r_rev"], ref["spans"], (lo, hi))


def _train_norms(bench: Benchmark, variant: str) -> str:
    """Mean abs(μ) per element during training: first logged value → last, seed-averaged."""
    first, last = [], []
    for s in bench.seeds:
        curve = s.runs.get(variant, {}).get("loc_abs_mean")
        if curve:
            first.append(curve[0][1])
            last.append(curve[-1][1])
    if not first:
        return "n/a"
    return f"{seed_cell(first, 3)} → {seed_cell(last, 3)}"


def informativeness_table(bench: Benchmark) -> str:
    """The informativeness diagnostics of every variant, across seeds."""
    n = len(bench.seeds)
    header = [
        "variant",
        "collapsed",
        "true z − z=0 (dB)",
        "true z − other z (dB)",
        "‖μ‖ (held-out)",
        "mean abs(μ) in training (first → last log)",
        "active dims",
        "R_rev 1k–2k (constant latent)",
        "change-region PSNR: true z / copy-source",
        "probe R²",
    ]
    rows = []
    for v in bench.variants:
        const = bench.values(v, lambda m: _constant_r_rev(m, "1k-2k"))
        rows.append(
            [
                v,
                f"{bench.collapsed_count(v)}/{n}",
                seed_cell(bench.values(v, info_value("gap_zero_db_mean")), 2, signed=True),
                seed_cell(bench.values(v, info_value("gap_shuffled_db_mean")), 2, signed=True),
                seed_cell(bench.values(v, info_value("mean_norm")), 3),
                _train_norms(bench, v),
                seed_cell(bench.values(v, info_value("active_fraction")), 2),
                f"{seed_cell(bench.values(v, band_value('1k-2k', 'r_rev')), 3)} "
                f"({fmt(statistics.fmean(const), 3) if const else 'n/a'})",
                f"{seed_cell(bench.values(v, _change_psnr('true_z')), 2)} / "
                f"{seed_cell(bench.values(v, _change_psnr('copy_source')), 2)}",
                seed_cell(bench.values(v, _probe_r2), 3),
            ]
        )
    return markdown_table(header, rows)


def gap_by_span_table(bench: Benchmark) -> str:
    """Per span: the true z's gain over z = 0 (dB) and, in brackets, the PSNR of z = 0 decoding,
    across seeds (a gap can be small because z = 0 decodes well, not only because z is unused)."""
    spans = bench.seeds[0].metrics[bench.variants[0]]["informativeness"]["spans"]

    def at(key: str, j: int) -> Callable[[Metrics], float]:
        return lambda m: m["informativeness"][key]["mean"][j]

    rows = [
        [v]
        + [
            f"{seed_cell(bench.values(v, at('gap_zero_db', j)), 2, signed=True)} "
            f"({seed_cell(bench.values(v, at('psnr_zero_z', j)), 2)})"
            for j in range(len(spans))
        ]
        for v in bench.variants
    ]
    return markdown_table(["variant"] + [f"{s}k" for s in spans], rows)


def _field_cell(bench: Benchmark, variant: str, name: str, digits: int, **kw: Any) -> str:
    """``variant``'s :data:`VARIANT_FIELDS` value ``name`` across seeds, or
    :data:`NOT_MEASURED`."""
    values = bench.values(variant, VARIANT_FIELDS[name])
    return seed_cell(values, digits, **kw) if values else NOT_MEASURED


def relations_table(bench: Benchmark) -> str:
    """R_comp and R_rev per span band (length-aware probe), next to R_comp through the model's
    own composition operator (3k–5k), σ and ρ, across seeds."""
    bands = list(bench.seeds[0].metrics[bench.variants[0]]["bands"])
    header = (
        ["variant"]
        + [f"R_comp {b}" for b in bands]
        + [f"R_rev {b}" for b in bands]
        + ["R_comp 3k-5k, own operator", "mean σ", "ρ"]
    )
    rows = [
        [v]
        + [seed_cell(bench.values(v, band_value(b, "r_comp")), 3) for b in bands]
        + [seed_cell(bench.values(v, band_value(b, "r_rev")), 3) for b in bands]
        + [
            _field_cell(bench, v, "r_comp_operator_3k5k", 3),
            _field_cell(bench, v, "sigma_mean", 3),
            _field_cell(bench, v, "rho", 4, signed=True),
        ]
        for v in bench.variants
    ]
    return markdown_table(header, rows)


def _moved_cell(value: bool | None) -> str:
    return NOT_MEASURED if value is None else ("yes" if value else "no")


def variance_table(bench: Benchmark) -> str:
    """σ (its mean and spreads) and ρ of every variant across seeds, and whether each moved from
    its initial value (:data:`NOT_MOVED_RULE`, on the seed means)."""
    header = [
        "variant",
        "mean σ",
        "spread of ℓ over transitions",
        "spread of σ over transitions",
        "spread of σ across dims",
        "ρ",
        "σ moved",
        "ρ moved",
    ]
    means = {v: bench.field_means(v) for v in bench.variants}
    # windows with a known uncertainty level: σ's rank correlation with it and with the motion
    known = [
        name
        for name in ("sigma_uncertainty_spearman", "sigma_displacement_spearman")
        if any(fields.get(name) is not None for fields in means.values())
    ]
    header += [
        {
            "sigma_uncertainty_spearman": "Spearman(σ, known level)",
            "sigma_displacement_spearman": "Spearman(σ, displacement)",
        }[name]
        for name in known
    ]
    rows = []
    for v, fields in means.items():
        rows.append(
            [
                v,
                _field_cell(bench, v, "sigma_mean", 3),
                _field_cell(bench, v, "log_var_std_across_transitions", 3),
                _field_cell(bench, v, "sigma_std_across_transitions", 3),
                _field_cell(bench, v, "sigma_std_across_dims", 3),
                _field_cell(bench, v, "rho", 4, signed=True),
                _moved_cell(variance_moved(fields)),
                _moved_cell(rho_moved(fields)),
            ]
            + [_field_cell(bench, v, name, 3, signed=True) for name in known]
        )
    return markdown_table(header, rows)


def reconstruction_table(bench: Benchmark, band: str = RECONSTRUCTION_BAND) -> str:
    """Direct and cumulative PSNR / SSIM over ``band`` next to copy-source, across seeds."""
    header = [
        "variant",
        "direct PSNR",
        "cumul. PSNR",
        "direct SSIM",
        "cumul. SSIM",
        "copy-source PSNR",
        "direct gain over copy (dB)",
    ]
    keys = [
        ("direct_psnr", 2),
        ("cumulative_psnr", 2),
        ("direct_ssim", 4),
        ("cumulative_ssim", 4),
        ("copy_source_psnr", 2),
    ]
    rows = [
        [v]
        + [seed_cell(bench.values(v, band_value(band, k)), d) for k, d in keys]
        + [seed_cell(bench.values(v, band_value(band, "direct_gain_psnr")), 2, signed=True)]
        for v in bench.variants
    ]
    return markdown_table(header, rows)


def ablation_table(bench: Benchmark, band: str = RECONSTRUCTION_BAND) -> str:
    """The paper's Table 3 layout (cumulative decoding, averaged over ``band``), across seeds."""
    header = ["variant", "PSNR ↑", "SSIM ↑", "R_comp ↓", "R_rev ↓"]
    rows = [
        [
            v,
            seed_cell(bench.values(v, band_value(band, "cumulative_psnr")), 3),
            seed_cell(bench.values(v, band_value(band, "cumulative_ssim")), 4),
            seed_cell(bench.values(v, band_value(band, "r_comp")), 4),
            seed_cell(bench.values(v, band_value(band, "r_rev")), 4),
        ]
        for v in ABLATION_VARIANTS
        if v in bench.variants
    ]
    return markdown_table(header, rows)


def cost_table(bench: Benchmark) -> str:
    """Training wall time and throughput per variant (whole process: start-up and checkpoints);
    with a ``threads`` column where a run records its thread count (a seed's other runs then
    count their session's, from its provenance), runs at different counts apart in each cell."""
    with_threads = any("threads" in r for s in bench.seeds for r in s.runs.values())
    header = ["variant", "steps", "batch", *(["threads"] if with_threads else [])]
    rows = []
    for v in bench.variants:
        seeds = [s for s in bench.seeds if v in s.runs and s.runs[v].get("wall_s")]
        if not seeds:
            continue
        runs = [s.runs[v] for s in seeds]
        threads = [s.runs[v].get("threads", s.made.get("threads")) for s in seeds]
        by_count = by_thread_count(runs, threads)
        rows.append(
            [
                v,
                str(runs[0]["steps"]),
                str(runs[0]["batch_size"]),
                *([threads_cell(threads)] if with_threads else []),
                thread_count_cell(by_count, lambda r: r["wall_s"] / 60),
                thread_count_cell(by_count, lambda r: r["steps"] * r["batch_size"] / r["wall_s"]),
            ]
        )
    table = markdown_table([*header, "wall (min)", "triplets/s"], rows)
    unknown = [
        f"{v} (seed {seed}, at least {at_least / 60:.1f} min)"
        for seed, v, at_least in unknown_wall_runs(bench)
    ]
    if not unknown:
        return table
    return (
        f"{table}\n\nWall time unknown (a launch ended without its runner seeing it end; the "
        f"seconds of the launches seen are a lower bound), not in the table: {', '.join(unknown)}."
    )


def unknown_wall_runs(bench: Benchmark) -> list[tuple[int, str, float]]:
    """``(seed, variant, seconds at least)`` of each run whose wall time is not known."""
    return [
        (s.seed, v, run["wall_s_at_least"])
        for s in bench.seeds
        for v, run in s.runs.items()
        if "wall_s" not in run and "wall_s_at_least" in run
    ]
