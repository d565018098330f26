"""``docs/RESULTS.md`` from stored metrics files: several seeds of several variants per benchmark.

A *benchmark* is a folder of the results store (``docs/results/<name>/``, written by
``python -m dlam.recipes.results``) holding ``run_info.json`` (commit, hardware, the exact
overrides), one ``seed<s>.json`` per seed — ``{"metrics": {variant: metrics.json},
"runs": {variant: {"wall_s", "steps", "batch_size", "loc_abs_mean"}}}`` — and the PNG figures of
the first seed. Everything this module prints is computed from those files: across seeds a cell
is ``mean ± sample std`` (``n`` seeds), and the claim checks compare seed-paired differences.
"""

from __future__ import annotations

import json
import math
import statistics
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from dlam.eval.libero_protocol import SUITE_LABELS
from dlam.eval.policy_protocol import paired_task_differences, pool_task_results
from dlam.eval.stats import band_mean
from dlam.eval.tables import fmt, markdown_table

__all__ = [
    "ABLATION_VARIANTS",
    "Benchmark",
    "SeedRun",
    "claim_checks",
    "load_benchmark",
    "load_policy_store",
    "policy_tables",
    "render_benchmark",
    "seed_cell",
]

Metrics = dict[str, Any]

#: The paper's Table 3 rows, in its order.
ABLATION_VARIANTS = ("dlam_no_relations", "dlam_mean_only", "dlam_rho0", "dlam")
_BAND_RECON = "3k-5k"


@dataclass
class SeedRun:
    """One seed of a benchmark: ``{variant: metrics}`` on shared windows, and training facts."""

    seed: int
    metrics: dict[str, Metrics]
    runs: dict[str, dict[str, Any]] = field(default_factory=dict)


@dataclass
class Benchmark:
    """All seeds of one benchmark, its provenance and its figures (paths relative to the doc)."""

    name: str
    run_info: dict[str, Any]
    seeds: list[SeedRun]
    figures: dict[str, str] = field(default_factory=dict)
    extra_wall_s: dict[str, float] = field(default_factory=dict)

    @property
    def variants(self) -> list[str]:
        """Variants present in every seed, in the first seed's order."""
        common = set.intersection(*(set(s.metrics) for s in self.seeds))
        return [v for v in self.seeds[0].metrics if v in common]

    def collapsed_count(self, variant: str) -> int:
        """In how many seeds the evaluation flagged ``variant``'s latent as collapsed."""
        return sum(bool(s.metrics[variant]["informativeness"]["collapsed"]) for s in self.seeds)

    def values(self, variant: str, get: Callable[[Metrics], Any]) -> list[float]:
        """``get(metrics)`` of ``variant`` in every seed, finite numbers only."""
        out = []
        for s in self.seeds:
            value = get(s.metrics[variant])
            if isinstance(value, int | float) and math.isfinite(value):
                out.append(float(value))
        return out


def load_benchmark(
    folder: str | Path, *, figures_relative_to: str | Path | None = None
) -> Benchmark:
    """Read one benchmark folder of the results store.

    Args:
        folder: ``docs/results/<name>``.

    Keyword Args:
        figures_relative_to: the folder of the document that will show the figures (default:
            ``folder`` itself).

    Raises:
        FileNotFoundError: no ``run_info.json`` or no ``seed*.json`` in ``folder``.
    """
    folder = Path(folder)
    info_path = folder / "run_info.json"
    if not info_path.is_file():
        raise FileNotFoundError(f"{info_path} is missing: not a results-store benchmark folder")
    seed_files = sorted(folder.glob("seed*.json"), key=lambda p: int(p.stem[4:]))
    if not seed_files:
        raise FileNotFoundError(f"no seed*.json in {folder}")
    seeds = []
    for path in seed_files:
        data = json.loads(path.read_text())
        seeds.append(SeedRun(int(path.stem[4:]), data["metrics"], data.get("runs", {})))
    base = Path(figures_relative_to) if figures_relative_to is not None else folder
    figures = {
        p.stem: str(p.relative_to(base)) if p.is_relative_to(base) else str(p)
        for p in sorted(folder.glob("*.png"))
    }
    info = json.loads(info_path.read_text())
    return Benchmark(folder.name, info, seeds, figures, info.get("extra_wall_s", {}))


def load_policy_store(folder: str | Path) -> tuple[dict[str, Any], dict[int, dict[str, Any]]]:
    """Read one policy folder of the results store.

    Args:
        folder: ``docs/results/<name>`` of a policy experiment.

    Returns:
        ``run_info.json`` and ``{seed: {"results": {policy: results.json}, "runs": {policy:
        facts}}}`` from its ``seed<s>.json`` files.
    """
    folder = Path(folder)
    info = json.loads((folder / "run_info.json").read_text())
    seeds = {int(p.stem[4:]): json.loads(p.read_text()) for p in sorted(folder.glob("seed*.json"))}
    return info, seeds


# --- cells ----------------------------------------------------------------------------------------
def seed_cell(values: Sequence[float], digits: int = 3, *, signed: bool = False) -> str:
    """``mean ± std`` over seeds (the sample std), the bare value for one seed, ``n/a`` for none."""
    if not values:
        return "n/a"
    mean = statistics.fmean(values)
    if len(values) == 1:
        return fmt(mean, digits, signed=signed)
    return f"{fmt(mean, digits, signed=signed)} ± {fmt(statistics.stdev(values), digits)}"


def _band(name: str, key: str) -> Callable[[Metrics], Any]:
    return lambda m: m["bands"][name][key]


def _info(key: str) -> Callable[[Metrics], Any]:
    return lambda m: m["informativeness"][key]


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


# --- tables ---------------------------------------------------------------------------------------
def informativeness_table(bench: Benchmark) -> str:
    """The issue-7 diagnostics of every variant, across seeds."""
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
                seed_cell(bench.values(v, _info("gap_zero_db_mean")), 2, signed=True),
                seed_cell(bench.values(v, _info("gap_shuffled_db_mean")), 2, signed=True),
                seed_cell(bench.values(v, _info("mean_norm")), 3),
                _train_norms(bench, v),
                seed_cell(bench.values(v, _info("active_fraction")), 2),
                f"{seed_cell(bench.values(v, _band('1k-2k', 'r_rev')), 3)} "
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


def relations_table(bench: Benchmark) -> str:
    """R_comp and R_rev per span band (length-aware probe), across seeds."""
    bands = list(bench.seeds[0].metrics[bench.variants[0]]["bands"])
    header = ["variant"] + [f"R_comp {b}" for b in bands] + [f"R_rev {b}" for b in bands]
    rows = [
        [v]
        + [seed_cell(bench.values(v, _band(b, "r_comp")), 3) for b in bands]
        + [seed_cell(bench.values(v, _band(b, "r_rev")), 3) for b in bands]
        for v in bench.variants
    ]
    return markdown_table(header, rows)


def reconstruction_table(bench: Benchmark, band: str = _BAND_RECON) -> str:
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
        + [seed_cell(bench.values(v, _band(band, k)), d) for k, d in keys]
        + [seed_cell(bench.values(v, _band(band, "direct_gain_psnr")), 2, signed=True)]
        for v in bench.variants
    ]
    return markdown_table(header, rows)


def ablation_table(bench: Benchmark, band: str = _BAND_RECON) -> str:
    """The paper's Table 3 layout (cumulative decoding, averaged over ``band``), across seeds."""
    header = ["variant", "PSNR ↑", "SSIM ↑", "R_comp ↓", "R_rev ↓"]
    rows = [
        [
            v,
            seed_cell(bench.values(v, _band(band, "cumulative_psnr")), 3),
            seed_cell(bench.values(v, _band(band, "cumulative_ssim")), 4),
            seed_cell(bench.values(v, _band(band, "r_comp")), 4),
            seed_cell(bench.values(v, _band(band, "r_rev")), 4),
        ]
        for v in ABLATION_VARIANTS
        if v in bench.variants
    ]
    return markdown_table(header, rows)


def cost_table(bench: Benchmark) -> str:
    """Training wall time and throughput per variant (whole process: start-up and checkpoints)."""
    header = ["variant", "steps", "batch", "wall (min)", "triplets/s"]
    rows = []
    for v in bench.variants:
        runs = [s.runs[v] for s in bench.seeds if v in s.runs and s.runs[v].get("wall_s")]
        if not runs:
            continue
        rate = [r["steps"] * r["batch_size"] / r["wall_s"] for r in runs]
        rows.append(
            [
                v,
                str(runs[0]["steps"]),
                str(runs[0]["batch_size"]),
                seed_cell([r["wall_s"] / 60 for r in runs], 1),
                seed_cell(rate, 1),
            ]
        )
    return markdown_table(header, rows)


# --- the paper's claims ---------------------------------------------------------------------------
def _per_span(get: Callable[[Metrics], list[Any]]) -> Callable[[Metrics], list[float]]:
    return lambda m: [x if isinstance(x, int | float) else math.nan for x in get(m)]


def _span_claim(
    bench: Benchmark,
    a: str,
    b: str,
    curve: Callable[[Metrics], list[float]],
    lower: bool,
    *,
    skip: int = 0,
) -> str:
    """Whether ``a`` beats ``b`` at every span (after the first ``skip``), per seed and on the
    seed mean."""

    def wins(ca: list[float], cb: list[float]) -> list[bool]:
        pairs = list(zip(ca, cb, strict=True))[skip:]
        return [(x < y) if lower else (x > y) for x, y in pairs]

    curves = [(curve(s.metrics[a]), curve(s.metrics[b])) for s in bench.seeds]
    per_seed = [all(wins(ca, cb)) for ca, cb in curves]
    mean_a = [statistics.fmean(c) for c in zip(*(ca for ca, _ in curves), strict=True)]
    mean_b = [statistics.fmean(c) for c in zip(*(cb for _, cb in curves), strict=True)]
    on_mean = wins(mean_a, mean_b)
    verdict = "holds" if all(on_mean) else ("fails" if not any(on_mean) else "partly")
    return (
        f"{verdict}: at {sum(on_mean)}/{len(on_mean)} spans on the seed mean; at every span in "
        f"{sum(per_seed)}/{len(per_seed)} seeds"
    )


def _band_claim(
    bench: Benchmark, a: str, b: str, get: Callable[[Metrics], Any], lower: bool, digits: int
) -> str:
    """Seed-paired difference ``a − b`` over a band and in how many seeds ``a`` is better."""
    pairs = [(get(s.metrics[a]), get(s.metrics[b])) for s in bench.seeds]
    diffs = [x - y for x, y in pairs if isinstance(x, int | float) and isinstance(y, int | float)]
    if not diffs:
        return "n/a"
    better = sum((d < 0) if lower else (d > 0) for d in diffs)
    mean = statistics.fmean(diffs)
    spread = statistics.stdev(diffs) if len(diffs) > 1 else 0.0
    verdict = "holds" if better == len(diffs) else ("fails" if better == 0 else "partly")
    if verdict == "holds" and len(diffs) > 1 and abs(mean) <= spread:
        verdict = "holds, within the seed spread"
    delta = seed_cell(diffs, digits, signed=True)
    return f"{verdict}: Δ = {delta}; better in {better}/{len(diffs)} seeds"


def claim_checks(bench: Benchmark) -> list[tuple[str, str]]:
    """The paper's representation claims, each with a verdict computed from the metrics.

    Returns:
        ``(claim, verdict)`` pairs for the claims whose variants the benchmark holds.
    """
    have = set(bench.variants)
    out: list[tuple[str, str]] = []
    rel = {k: _per_span(lambda m, k=k: m["relations"][k]["mean"]) for k in ("r_comp", "r_rev")}
    for other in ("alam", "lam"):
        if {"dlam", other} <= have:
            # one segment composes to itself: R_comp is 0 for every model at span 1k
            for key, label, skip in (("r_comp", "R_comp", 1), ("r_rev", "R_rev", 0)):
                out.append(
                    (
                        f"DLAM's {label} is below {other.upper()}'s at every span"
                        + (" from 2k" if skip else ""),
                        _span_claim(bench, "dlam", other, rel[key], lower=True, skip=skip),
                    )
                )
    if {"dlam", "alam"} <= have:
        for mode in ("direct", "cumulative"):
            curve = _per_span(lambda m, mode=mode: m["reconstruction"][mode]["psnr"]["mean"])
            out.append(
                (
                    f"DLAM's {mode} PSNR is above ALAM's at every span",
                    _span_claim(bench, "dlam", "alam", curve, lower=False),
                )
            )
    if "dlam" in have:
        for key, label, lower, digits in (
            ("cumulative_psnr", "cumulative PSNR", False, 3),
            ("r_comp", "R_comp", True, 4),
            ("r_rev", "R_rev", True, 4),
        ):
            for other in (v for v in ABLATION_VARIANTS[:-1] if v in have):
                out.append(
                    (
                        f"Ablation (3k–5k): full DLAM beats {other} on {label}",
                        _band_claim(bench, "dlam", other, _band(_BAND_RECON, key), lower, digits),
                    )
                )
    return out


# --- the document ---------------------------------------------------------------------------------
def acceptance(bench: Benchmark, *, min_gap_db: float = 3.0) -> list[tuple[str, str]]:
    """Issue 7's acceptance: every variant's z-vs-z=0 gap ≥ ``min_gap_db`` (on the seed mean,
    naming the seeds below it); DLAM's R_rev < 1 in every seed."""
    out, gap = [], _info("gap_zero_db_mean")
    for v in bench.variants:
        gaps = bench.values(v, gap)
        below = [s.seed for s in bench.seeds if not gap(s.metrics[v]) >= min_gap_db]  # NaN too
        if not gaps or statistics.fmean(gaps) < min_gap_db:
            status = "not met"
        elif below:
            status = f"met on the seed mean; below it in seed {', '.join(map(str, below))}"
        else:
            status = "met in every seed" if len(bench.seeds) > 1 else "met"
        out.append((f"{v}: z-vs-z=0 gap ≥ {min_gap_db:g} dB", status))
    if "dlam" in bench.variants:
        r_rev = bench.values("dlam", _band("1k-2k", "r_rev"))
        ok = bool(r_rev) and max(r_rev) < 1.0
        out.append(("dlam: R_rev (1k–2k) below 1 in every seed", "met" if ok else "not met"))
    return out


def informative_variants(bench: Benchmark) -> list[str]:
    """Variants whose latent is not flagged collapsed in a majority of seeds."""
    n = len(bench.seeds)
    return [v for v in bench.variants if 2 * bench.collapsed_count(v) < n]


def render_benchmark(
    bench: Benchmark, *, title: str, description: str, comparison: bool = True
) -> str:
    """One benchmark's section: provenance, informativeness, then (with ``comparison``) the
    acceptance check and — only when the latents are informative — the paper-style comparison
    and the claim checks; last the training cost."""
    info = bench.run_info
    seeds = ", ".join(str(s.seed) for s in bench.seeds)
    settings = info.get("settings", {})
    provenance = [
        f"- seeds: {seeds}; variants: {', '.join(bench.variants)}",
        f"- hardware: {info.get('hardware')}, {info.get('threads')} thread(s) per run, "
        f"torch {info.get('torch')}; commit `{info.get('commit')}`"
        + (" (with uncommitted changes)" if info.get("dirty") else "")
        + f"; started {info.get('started')}",
    ]
    provenance += [
        f"- {key}: `{value}`" for key, value in settings.items() if key not in ("variants", "seeds")
    ]
    total = sum(r.get("wall_s", 0) for s in bench.seeds for r in s.runs.values())
    total += sum(bench.extra_wall_s.values())
    extra = ", ".join(f"{k} {v / 60:.1f} min" for k, v in bench.extra_wall_s.items())
    provenance.append(
        f"- wall time: {total / 60:.1f} min in all" + (f" (of which {extra})" if extra else "")
    )
    parts = [f"## {title}", description, "\n".join(provenance)]
    parts += ["### Informativeness (is the latent used at all?)", informativeness_table(bench)]
    parts.append(
        "Gaps: PSNR of decoding with the true z minus decoding with z = 0 / with another window's "
        "z, averaged over spans 1k–5k. Active dims: fraction of the K·d dimensions whose mean KL "
        "to N(0, 1) exceeds the threshold (point variants: variance of the mean across "
        "transitions). Probe R²: ridge probe from the k-gap means to the true summed action "
        "(MetaWorld) or displacement (synthetic), held-out episodes."
    )
    parts += [
        "True z − z = 0 by span (dB; in brackets the PSNR of decoding with z = 0):",
        gap_by_span_table(bench),
    ]
    if comparison:
        parts += _comparison_parts(bench)
    parts += ["### Cost", cost_table(bench)]
    return "\n\n".join(p for p in parts if p)


def _comparison_parts(bench: Benchmark) -> list[str]:
    parts = [
        "### Acceptance (issue 7)",
        markdown_table(["criterion", "status"], [list(a) for a in acceptance(bench)]),
    ]
    informative = informative_variants(bench)
    if len(informative) < len(bench.variants):
        collapsed = [v for v in bench.variants if v not in informative]
        parts.append(
            f"Collapsed in a majority of seeds: {', '.join(collapsed)}. "
            + (
                "The paper-style comparison below is shown for completeness; rows of collapsed "
                "variants measure a latent the decoder does not use."
                if informative
                else "Every variant collapsed, so no paper-style comparison is shown: it would "
                "compare latents that the decoder ignores. The full metrics are in the seed "
                "files of this benchmark."
            )
        )
    if informative:
        figures = "\n\n".join(f"![{name}]({path})" for name, path in bench.figures.items())
        parts += [
            "### Relation residuals by span band (length-aware probe; lower is better)",
            relations_table(bench),
            "### Reconstruction over 3k–5k",
            reconstruction_table(bench),
            *(
                [
                    "### Ablation layout (paper Table 3): cumulative decoding, averaged over 3k–5k",
                    ablation_table(bench),
                ]
                if sum(v in bench.variants for v in ABLATION_VARIANTS) > 1
                else []
            ),
            "### The paper's claims, checked",
            markdown_table(["claim", "verdict"], [list(c) for c in claim_checks(bench)]),
            figures,
        ]
    return parts


# --- policies -------------------------------------------------------------------------------------
_TIERS = (("easy", "Easy"), ("medium", "Med"), ("hard", "Hard"), ("very_hard", "V-Hard"))


def _percent_cell(values: Sequence[float | None]) -> str:
    return seed_cell([100 * v for v in values if v is not None], 1)


def _protocol_line(result: Mapping[str, Any], seeds: Sequence[int]) -> str:
    """What the evaluation of ``result`` (a results.json) ran, in words, and how the per-task
    table reads (one seed's outcomes, or several seeds' pooled)."""
    head = f"Protocol `{result['protocol']}` (env preset `{result['env_preset']}`): "
    if result.get("benchmark") == "libero":
        states = result["init_states"]
        limits = ", ".join(f"{k} {v}" for k, v in result["max_episode_steps"].items())
        head += (
            f"{result['trials_per_task']} trials per task from init states {states[0]}-"
            f"{states[-1]}, at most {limits} steps after a {result['num_steps_wait']}-step "
            f"wait"
        )
    else:
        head += (
            f"{result['episodes_per_task']} episodes per task, at most "
            f"{result['max_episode_steps']} steps"
        )
    listed = ", ".join(str(s) for s in seeds)
    which = f"seed {listed}" if len(seeds) == 1 else f"seeds {listed}, pooled"
    return (
        f"{head}, re-planning every {result['replan_every']} steps. Per task ({which}): "
        "success % [Wilson 95 % interval] (successes/episodes)."
    )


def _task_cell(entry: Mapping[str, Any] | None) -> str:
    """``success % [Wilson 95 %] (successes/episodes[, n crashed])`` of one task's outcomes."""
    if entry is None:
        return "n/a"
    lo, hi = entry["wilson95"]
    errors = entry["errors"]
    crashed = len(errors) if isinstance(errors, list) else int(errors)
    note = f", {crashed} crashed" if crashed else ""
    return (
        f"{100 * entry['success_rate']:.0f} [{100 * lo:.0f}, {100 * hi:.0f}] "
        f"({entry['successes']}/{entry['episodes']}{note})"
    )


def _seed_tables(
    seeds: dict[int, dict[str, Any]], policies: list[str]
) -> tuple[list[str], list[str]]:
    """With several seeds: each policy's task-mean success per seed and its mean ± sample std;
    then per-task success pooled over seeds and each policy's paired per-task difference from
    action_only (pooled rates)."""
    order = sorted(seeds)
    per_seed_rows = []
    pooled: dict[str, dict[str, dict[str, Any]]] = {}
    for p in policies:
        means = [
            seeds[s]["results"][p]["task_mean"] if p in seeds[s]["results"] else None for s in order
        ]
        per_seed_rows.append(
            [p, *(fmt(100 * m, 1) if m is not None else "n/a" for m in means), _percent_cell(means)]
        )
        pooled[p] = pool_task_results(
            [seeds[s]["results"][p]["tasks"] for s in order if p in seeds[s]["results"]]
        )
    tasks = list(pooled[policies[0]])
    by_seed = [
        "Task-mean success per seed (%):",
        markdown_table(["policy", *(f"seed {s}" for s in order), "mean ± std"], per_seed_rows),
    ]
    task_rows = [[t, *(_task_cell(pooled[p].get(t)) for p in policies)] for t in tasks]
    parts = [markdown_table(["task"] + policies, task_rows)]
    baseline = "action_only"
    others = [p for p in policies if p != baseline]
    if baseline in pooled and others:
        base_rates = {t: e["success_rate"] for t, e in pooled[baseline].items()}
        rows = []
        for p in others:
            d = paired_task_differences(
                {t: e["success_rate"] for t, e in pooled[p].items()}, base_rates
            )
            rows.append(
                [
                    p,
                    str(d["tasks"]),
                    fmt(100 * d["mean_difference"], 1, signed=True),
                    str(d["better"]),
                    str(d["worse"]),
                    str(d["tied"]),
                ]
            )
        parts += [
            f"Paired per-task differences from {baseline} (success pooled over seeds, "
            "percentage points):",
            markdown_table(["policy", "tasks", "mean difference", "better", "worse", "tied"], rows),
        ]
    return by_seed, parts


def policy_tables(seeds: dict[int, dict[str, Any]], *, collapsed: dict[str, str]) -> str:
    """The paper's Table 1 layout (MetaWorld: success % per tier and their macro average) or
    Table 2 layout (LIBERO: per suite and their average; suites not evaluated are ``n/a``) for
    every policy, then per-task success with the Wilson 95 % interval: of the one seed, or with
    several seeds, pooled over them after a table of each policy's task-mean success per seed
    (and its mean ± sample std), followed by the paired per-task differences from action_only;
    last the cost of the first seed's runs (named so with several seeds).

    Args:
        seeds: ``{seed: {"results": {policy: results.json}, "runs": {policy: facts}}}``.
        collapsed: ``{policy: note}`` on the encoder behind each latent stream.
    """
    first = seeds[min(seeds)]
    policies = list(first["results"])
    r0 = first["results"][policies[0]]
    if r0.get("benchmark") == "libero":
        group_key, average = "suites", "Avg"
        groups = [(suite, SUITE_LABELS.get(suite, suite)) for suite in r0["suites"]]
    else:
        group_key, average, groups = "tiers", "Avg (tiers)", list(_TIERS)
    header = ["policy", "encoder latent"] + [t for _, t in groups] + [average, "task mean"]
    rows = []
    for p in policies:
        per_seed = [s["results"][p] for s in seeds.values() if p in s["results"]]
        rows.append(
            [p, collapsed.get(p, "none" if p == "action_only" else "n/a")]
            + [_percent_cell([r[group_key][key]["mean"] for r in per_seed]) for key, _ in groups]
            + [
                _percent_cell([r["average"] for r in per_seed]),
                _percent_cell([r["task_mean"] for r in per_seed]),
            ]
        )
    by_seed: list[str] = []
    if len(seeds) > 1:
        by_seed, per_task = _seed_tables(seeds, policies)
    else:
        tasks = list(first["results"][policies[0]]["tasks"])
        task_rows = [
            [task, *(_task_cell(first["results"][p]["tasks"].get(task)) for p in policies)]
            for task in tasks
        ]
        per_task = [markdown_table(["task"] + policies, task_rows)]
    cost = []
    for p in policies:
        facts = first["runs"].get(p, {})
        train_s, eval_s = facts.get("wall_s"), facts.get("eval_wall_s")
        samples = facts.get("steps", 0) * facts.get("batch_size", 0)
        episodes = first["results"][p]["tasks"]
        episodes = sum(entry["episodes"] for entry in episodes.values())
        cost.append(
            [
                p,
                str(facts.get("steps", "n/a")),
                str(facts.get("batch_size", "n/a")),
                fmt(train_s / 60, 1) if train_s else "n/a",
                fmt(samples / train_s, 0) if train_s and samples else "n/a",
                fmt(eval_s / 60, 1) if eval_s else "n/a",
                fmt(episodes / (eval_s / 60), 1) if eval_s else "n/a",
            ]
        )
    return "\n\n".join(
        [
            markdown_table(header, rows),
            *by_seed,
            _protocol_line(r0, sorted(seeds)),
            *per_task,
            *([f"Cost of the seed {min(seeds)} runs:"] if len(seeds) > 1 else []),
            markdown_table(
                [
                    "policy",
                    "steps",
                    "batch",
                    "training (min)",
                    "training samples/s",
                    "evaluation (min)",
                    "episodes/min",
                ],
                cost,
            ),
        ]
    )
