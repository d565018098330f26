"""``docs/RESULTS.md`` from stored metrics files: several seeds of several variants per benchmark.

A *benchmark* is a folder of the results store (``docs/results/<name>/``, written by
``python -m dlam.recipes.results``) holding ``run_info.json`` (commit, hardware, the exact
overrides), one ``seed<s>.json`` per seed — ``{"metrics": {variant: metrics.json},
"runs": {variant: {"wall_s", "steps", "batch_size", "loc_abs_mean"}}}`` — and the PNG figures of
the first seed. Everything this module prints is computed from those files: across seeds a cell
is ``mean ± sample std`` (``n`` seeds), and the claim checks compare seed-paired differences.

Claims that concern DLAM's learned variance or its ρ (full DLAM against ``dlam_mean_only`` and
against ``dlam_rho0``) read "not testable here" when DLAM's σ or ρ did not move from its initial
value (σ = 1, ρ = 0): the rule is :func:`variance_moved` and :func:`rho_moved`, in words
:data:`NOT_MOVED_RULE`.

The pages of the document are data too: every experiment has a page of its own,
``docs/results/<name>.md``, except those that ``dlam/configs/experiment/_pages.yaml`` gathers on
a shared page (:func:`load_pages`).
"""

from __future__ import annotations

import json
import math
import statistics
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from omegaconf import OmegaConf

from dlam.eval.libero_protocol import SUITE_LABELS
from dlam.eval.policy_protocol import paired_task_differences, pool_task_results
from dlam.eval.stats import band_mean
from dlam.eval.tables import fmt, markdown_table
from dlam.experiments import experiment_folder

__all__ = [
    "ABLATION_VARIANTS",
    "NOT_MOVED_RULE",
    "VARIANT_FIELDS",
    "Benchmark",
    "Claim",
    "Page",
    "SeedRun",
    "claim_checks",
    "claims",
    "load_benchmark",
    "load_pages",
    "load_policy_store",
    "moved",
    "page_of",
    "policy_tables",
    "provenance_lines",
    "render_benchmark",
    "rho_moved",
    "seed_cell",
    "threads_cell",
    "variance_moved",
]

Metrics = dict[str, Any]

#: The paper's Table 3 rows, in its order.
ABLATION_VARIANTS = ("dlam_no_relations", "dlam_mean_only", "dlam_rho0", "dlam")
_BAND_RECON = "3k-5k"
#: What an unmeasured value reads in the tables.
NOT_MEASURED = "n/a (not measured)"


def _at(*path: str) -> Callable[[Metrics], Any]:
    """A getter of the nested entry ``path`` of a metrics dict (``None`` where any key is
    missing)."""

    def get(metrics: Metrics) -> Any:
        value: Any = metrics
        for key in path:
            if not isinstance(value, Mapping) or key not in value:
                return None
            value = value[key]
        return value

    return get


#: Each headline field of a variant and where ``metrics.json`` holds it (``None``: not measured);
#: the tables read the same getters.
VARIANT_FIELDS: dict[str, Callable[[Metrics], Any]] = {
    "gap_zero_db": _at("informativeness", "gap_zero_db_mean"),
    "gap_other_db": _at("informativeness", "gap_shuffled_db_mean"),
    "r_comp_3k5k": _at("bands", "3k-5k", "r_comp"),
    "r_comp_operator_3k5k": _at("bands", "3k-5k", "r_comp_operator"),
    "r_rev_1k2k": _at("bands", "1k-2k", "r_rev"),
    "direct_psnr_3k5k": _at("bands", "3k-5k", "direct_psnr"),
    "cumulative_psnr_3k5k": _at("bands", "3k-5k", "cumulative_psnr"),
    "copy_psnr_3k5k": _at("bands", "3k-5k", "copy_source_psnr"),
    "sigma_mean": _at("variance", "sigma", "mean"),
    "sigma_std_across_transitions": _at("variance", "sigma", "std_across_transitions"),
    "log_var_std_across_transitions": _at("variance", "log_var_std_across_transitions"),
    "sigma_uncertainty_spearman": _at("variance", "true_uncertainty_spearman"),
    "sigma_displacement_spearman": _at("variance", "sigma_displacement_spearman"),
    "sigma_std_across_dims": _at("variance", "sigma", "std_across_dims"),
    "rho": _at("model", "rho"),
}


def is_finite(value: Any) -> bool:
    """Whether ``value`` is a finite number (not a bool)."""
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def seed_mean(values: Sequence[Any]) -> float | None:
    """The mean of ``values`` (one per seed), ``None`` unless every one is a finite number."""
    if not values or not all(is_finite(v) for v in values):
        return None
    return statistics.fmean(float(v) for v in values)


# --- did σ and ρ move from their initial values? --------------------------------------------------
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


@dataclass
class SeedRun:
    """One seed of a benchmark: ``{variant: metrics}`` on shared windows, and training facts."""

    seed: int
    metrics: dict[str, Metrics]
    runs: dict[str, dict[str, Any]] = field(default_factory=dict)
    #: how and where this seed was made (``dlam.recipes.results.PROVENANCE_FIELDS``); empty in a
    #: store written before seeds carried it (the store's run_info made them all)
    made: dict[str, Any] = field(default_factory=dict)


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

    def field_means(self, variant: str) -> dict[str, float | None]:
        """``variant``'s seed means of :data:`VARIANT_FIELDS` (``None``: not measured in some
        seed)."""
        return {
            name: seed_mean([get(s.metrics[variant]) for s in self.seeds])
            for name, get in VARIANT_FIELDS.items()
        }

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
        seeds.append(
            SeedRun(int(path.stem[4:]), data["metrics"], data.get("runs", {}), data.get("made", {}))
        )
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


# --- pages --------------------------------------------------------------------------------------
_PAGES_FILE = "_pages.yaml"


@dataclass(frozen=True)
class Page:
    """A page of the results that gathers several experiments' sections (``_pages.yaml``).

    Attributes:
        name: the page's file is ``<store>/<name>.md``.
        title: its heading.
        intro: the prose under the heading, verbatim.
        experiments: the experiments whose sections it holds (in document order on the page).
    """

    name: str
    title: str
    intro: str
    experiments: tuple[str, ...]


def load_pages(folder: str | Path | None = None) -> tuple[Page, ...]:
    """The shared pages of ``folder``'s ``_pages.yaml`` (default: this package's experiment
    folder); every experiment it does not list has a page of its own.

    Raises:
        ValueError: a page without exactly the keys ``title``, ``intro`` and ``experiments``, or
            an experiment listed twice.
    """
    root = experiment_folder() if folder is None else Path(folder)
    path = root / _PAGES_FILE
    if not path.is_file():
        return ()
    values = OmegaConf.to_container(OmegaConf.create(path.read_text(encoding="utf-8")))
    pages, seen = [], []
    for name, page in (values or {}).items():
        if not isinstance(page, dict) or set(page) != {"title", "intro", "experiments"}:
            raise ValueError(f"{path}: page {name!r} needs exactly title, intro and experiments")
        seen += page["experiments"]
        pages.append(Page(str(name), page["title"], page["intro"], tuple(page["experiments"])))
    repeated = sorted({n for n in seen if seen.count(n) > 1})
    if repeated:
        raise ValueError(f"{path}: experiments on more than one page: {repeated}")
    return tuple(pages)


def page_of(name: str, pages: Sequence[Page]) -> str:
    """The page (its name, the file ``<name>.md`` of the store) that holds experiment
    ``name``'s section."""
    return next((p.name for p in pages if name in p.experiments), name)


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
        + [seed_cell(bench.values(v, _band(b, "r_comp")), 3) for b in bands]
        + [seed_cell(bench.values(v, _band(b, "r_rev")), 3) for b in bands]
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


def threads_cell(counts: Sequence[Any]) -> str:
    """The distinct CPU thread counts of some runs, ``1`` or ``1, 2`` (``n/a``: none known)."""
    known = sorted({c for c in counts if isinstance(c, int)})
    return ", ".join(str(c) for c in known) if known else "n/a"


def _by_count_cell(
    by_count: Mapping[Any, Sequence[dict[str, Any]]], get: Callable[[dict[str, Any]], float]
) -> str:
    """:func:`seed_cell` of ``get`` over runs grouped by thread count: ``"3.3 at 1; 1.7 at 2"``
    where there are several counts."""
    parts = {count: seed_cell([get(r) for r in runs], 1) for count, runs in by_count.items()}
    if len(parts) == 1:
        return next(iter(parts.values()))
    return "; ".join(f"{text} at {threads_cell([count])}" for count, text in parts.items())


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
        # runs at different thread counts are not averaged together: one cell part per count
        by_count: dict[Any, list[dict[str, Any]]] = {}
        for run, count in zip(runs, threads, strict=True):
            by_count.setdefault(count, []).append(run)
        rows.append(
            [
                v,
                str(runs[0]["steps"]),
                str(runs[0]["batch_size"]),
                *([threads_cell(threads)] if with_threads else []),
                _by_count_cell(by_count, lambda r: r["wall_s"] / 60),
                _by_count_cell(by_count, lambda r: r["steps"] * r["batch_size"] / r["wall_s"]),
            ]
        )
    return markdown_table([*header, "wall (min)", "triplets/s"], rows)


# --- the paper's claims ---------------------------------------------------------------------------
#: The verdicts of a claim, in the order the headline counts them.
VERDICTS = ("holds", "partly", "fails", "not testable here", "n/a")


@dataclass(frozen=True)
class Claim:
    """One of the paper's claims checked on a benchmark.

    Attributes:
        claim: the claim, in words.
        verdict: one of :data:`VERDICTS`.
        detail: what the verdict rests on (spans, the seed-paired difference, ...).
        seeds_better: in how many seeds the claim holds (at every span, or better on the band);
            ``None`` where nothing was compared.
        seeds: of how many seeds.
        concerns: ``"variance"`` or ``"rho"`` for a claim about DLAM's learned variance or ρ.
        within_spread: a claim that holds in every seed by less than the seeds' spread.
    """

    claim: str
    verdict: str
    detail: str
    seeds_better: int | None = None
    seeds: int | None = None
    concerns: str | None = None
    within_spread: bool = False

    @property
    def text(self) -> str:
        """The verdict cell of the claims table."""
        verdict = self.verdict + (", within the seed spread" if self.within_spread else "")
        return f"{verdict}: {self.detail}" if self.detail else verdict


def _per_span(get: Callable[[Metrics], list[Any]]) -> Callable[[Metrics], list[float]]:
    return lambda m: [x if isinstance(x, int | float) else math.nan for x in get(m)]


def _span_claim(
    bench: Benchmark,
    claim: str,
    pair: tuple[str, str],
    curve: Callable[[Metrics], list[float]],
    lower: bool,
    *,
    skip: int = 0,
) -> Claim:
    """Whether ``a`` beats ``b`` (``pair``) at every span (after the first ``skip``), per seed and
    on the seed mean."""
    a, b = pair

    def wins(ca: list[float], cb: list[float]) -> list[bool]:
        pairs = list(zip(ca, cb, strict=True))[skip:]
        return [(x < y) if lower else (x > y) for x, y in pairs]

    curves = [(curve(s.metrics[a]), curve(s.metrics[b])) for s in bench.seeds]
    per_seed = [all(wins(ca, cb)) for ca, cb in curves]
    mean_a = [statistics.fmean(c) for c in zip(*(ca for ca, _ in curves), strict=True)]
    mean_b = [statistics.fmean(c) for c in zip(*(cb for _, cb in curves), strict=True)]
    on_mean = wins(mean_a, mean_b)
    verdict = "holds" if all(on_mean) else ("fails" if not any(on_mean) else "partly")
    detail = (
        f"at {sum(on_mean)}/{len(on_mean)} spans on the seed mean; at every span in "
        f"{sum(per_seed)}/{len(per_seed)} seeds"
    )
    return Claim(claim, verdict, detail, sum(per_seed), len(per_seed))


def _band_claim(
    bench: Benchmark,
    claim: str,
    pair: tuple[str, str],
    get: Callable[[Metrics], Any],
    lower: bool,
    digits: int,
) -> Claim:
    """Seed-paired difference ``a − b`` (``pair``) over a band and in how many seeds ``a`` is
    better."""
    a, b = pair
    pairs = [(get(s.metrics[a]), get(s.metrics[b])) for s in bench.seeds]
    diffs = [x - y for x, y in pairs if isinstance(x, int | float) and isinstance(y, int | float)]
    if not diffs:
        return Claim(claim, "n/a", "")
    better = sum((d < 0) if lower else (d > 0) for d in diffs)
    mean = statistics.fmean(diffs)
    spread = statistics.stdev(diffs) if len(diffs) > 1 else 0.0
    verdict = "holds" if better == len(diffs) else ("fails" if better == 0 else "partly")
    within = verdict == "holds" and len(diffs) > 1 and abs(mean) <= spread
    delta = seed_cell(diffs, digits, signed=True)
    detail = f"Δ = {delta}; better in {better}/{len(diffs)} seeds"
    return Claim(claim, verdict, detail, better, len(diffs), within_spread=within)


#: Which learned quantity an ablation row removes: the claims against it concern that quantity.
_ABLATION_CONCERNS = {"dlam_mean_only": "variance", "dlam_rho0": "rho"}


def moved(bench: Benchmark) -> dict[str, bool | None]:
    """Whether the full DLAM's σ and ρ moved from their initial values (``{"variance": ...,
    "rho": ...}``, :func:`variance_moved` and :func:`rho_moved` of its seed means; ``None``: no
    dlam variant or not measured)."""
    if "dlam" not in bench.variants:
        return {"variance": None, "rho": None}
    fields = bench.field_means("dlam")
    return {"variance": variance_moved(fields), "rho": rho_moved(fields)}


def _untestable(claim: Claim, moves: Mapping[str, bool | None]) -> Claim:
    """``claim`` marked "not testable here" when it concerns a quantity that did not move."""
    if claim.concerns is None or moves.get(claim.concerns) is not False:
        return claim
    what = "σ did not move from 1" if claim.concerns == "variance" else "ρ did not move from 0"
    detail = f"{what}; measured {claim.text}"
    return replace(claim, verdict="not testable here", detail=detail, within_spread=False)


def claims(bench: Benchmark) -> list[Claim]:
    """The paper's representation claims, each with a verdict computed from the metrics; claims
    about DLAM's learned variance or ρ are "not testable here" when it did not move
    (:data:`NOT_MOVED_RULE`).

    Returns:
        one :class:`Claim` per claim whose variants the benchmark holds.
    """
    have = set(bench.variants)
    out: list[Claim] = []
    rel = {k: _per_span(lambda m, k=k: m["relations"][k]["mean"]) for k in ("r_comp", "r_rev")}
    for other in ("alam", "lam"):
        if {"dlam", other} <= have:
            # one segment composes to itself: R_comp is 0 for every model at span 1k
            for key, label, skip in (("r_comp", "R_comp", 1), ("r_rev", "R_rev", 0)):
                claim = f"DLAM's {label} is below {other.upper()}'s at every span" + (
                    " from 2k" if skip else ""
                )
                pair = ("dlam", other)
                out.append(_span_claim(bench, claim, pair, rel[key], lower=True, skip=skip))
    if {"dlam", "alam"} <= have:
        for mode in ("direct", "cumulative"):
            curve = _per_span(lambda m, mode=mode: m["reconstruction"][mode]["psnr"]["mean"])
            claim = f"DLAM's {mode} PSNR is above ALAM's at every span"
            out.append(_span_claim(bench, claim, ("dlam", "alam"), curve, lower=False))
    if "dlam" in have:
        moves = moved(bench)
        for key, label, lower, digits in (
            ("cumulative_psnr", "cumulative PSNR", False, 3),
            ("r_comp", "R_comp", True, 4),
            ("r_rev", "R_rev", True, 4),
        ):
            for other in (v for v in ABLATION_VARIANTS[:-1] if v in have):
                claim = f"Ablation (3k–5k): full DLAM beats {other} on {label}"
                get = _band(_BAND_RECON, key)
                checked = _band_claim(bench, claim, ("dlam", other), get, lower, digits)
                checked = replace(checked, concerns=_ABLATION_CONCERNS.get(other))
                out.append(_untestable(checked, moves))
    return out


def claim_checks(bench: Benchmark) -> list[tuple[str, str]]:
    """:func:`claims` as ``(claim, verdict cell)`` pairs, the rows of the claims table."""
    return [(c.claim, c.text) for c in claims(bench)]


# --- the document ---------------------------------------------------------------------------------
def acceptance(bench: Benchmark, *, min_gap_db: float = 3.0) -> list[tuple[str, str]]:
    """The latent-use criteria: every variant's z-vs-z=0 gap ≥ ``min_gap_db`` (on the seed mean,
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


def _made_line(made: dict[str, Any]) -> str:
    """Hardware, threads, torch, commit and start of a run_info or a seed's ``made``."""
    return (
        f"{made.get('hardware')}, {made.get('threads')} thread(s) per run, "
        f"torch {made.get('torch')}; commit `{made.get('commit')}`"
        + (" (with uncommitted changes)" if made.get("dirty") else "")
        + f"; started {made.get('started')}"
    )


def provenance_lines(
    info: dict[str, Any],
    made_by_seed: dict[int | str, dict[str, Any]],
    line: Callable[[dict[str, Any]], str] = _made_line,
) -> list[str]:
    """The provenance of a page's seeds: one ``- hardware:`` line from ``info`` (the store's
    run_info) when every seed was made alike, else one ``- seed <s>:`` line per seed (seeds made
    in different sessions); a seed without ``made`` (an older store) was made by ``info``."""
    lines = {seed: line(made or info) for seed, made in made_by_seed.items()}
    if len(set(lines.values())) <= 1:
        return [f"- hardware: {line(info)}"]
    return [f"- seed {seed}: {text}" for seed, text in lines.items()]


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
        *provenance_lines(info, {s.seed: s.made for s in bench.seeds}),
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
        "### Learned variance and ρ (have they moved from their initial values?)",
        variance_table(bench),
        "σ is the per-dimension standard deviation exp(ℓ/2) of the held-out k-gap transitions "
        "(ℓ the log-variance), ρ the shared correlation of the normalized composition operator. "
        f"{NOT_MOVED_RULE}. Claims about the learned variance (full DLAM against dlam_mean_only) "
        "or ρ (against dlam_rho0) read *not testable here* where the full DLAM's σ or ρ did not "
        "move.",
    ]
    if comparison:
        parts += _comparison_parts(bench)
    parts += ["### Cost", cost_table(bench)]
    return "\n\n".join(p for p in parts if p)


def _comparison_parts(bench: Benchmark) -> list[str]:
    parts = [
        "### Acceptance (the latent-use criteria)",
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
    then per-task success pooled over seeds and the paired per-task differences from action_only
    (:func:`_paired_parts`)."""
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
    return by_seed, parts + _paired_parts(pooled, policies, order)


def _paired_parts(
    pooled: Mapping[str, Mapping[str, Mapping[str, Any]]],
    policies: Sequence[str],
    seeds: Sequence[int],
) -> list[str]:
    """With action_only and another policy: each other policy's per-task success minus
    action_only's (pooled over ``seeds``), then per policy the mean of those differences over the
    tasks both evaluated with its 95 % t-interval over tasks and how many tasks it is above,
    below and level with action_only; nothing otherwise."""
    baseline = "action_only"
    others = [p for p in policies if p != baseline]
    if baseline not in pooled or not others:
        return []
    base = {t: e["success_rate"] for t, e in pooled[baseline].items()}
    rates = {p: {t: e["success_rate"] for t, e in pooled[p].items()} for p in others}
    listed = ", ".join(str(s) for s in seeds)
    which = f"seed {listed}" if len(seeds) == 1 else f"seeds {listed}, pooled"

    def cell(p: str, task: str) -> str:
        if task not in rates[p] or not (is_finite(rates[p][task]) and is_finite(base[task])):
            return "n/a"
        return fmt(100 * (rates[p][task] - base[task]), 1, signed=True)

    task_rows = [[t, *(cell(p, t) for p in others)] for t in base]
    rows = []
    for p in others:
        common = [t for t in base if t in rates[p]]
        d = paired_task_differences({t: rates[p][t] for t in common}, base)
        mean, (low, high) = d["mean_difference"], d["t95"]
        interval = (
            f"[{fmt(100 * low, 1, signed=True)}, {fmt(100 * high, 1, signed=True)}]"
            if is_finite(low)
            else "n/a"
        )
        rows.append(
            [
                p,
                str(d["tasks"]),
                fmt(100 * mean, 1, signed=True) if is_finite(mean) else "n/a",
                interval,
                str(d["better"]),
                str(d["worse"]),
                str(d["tied"]),
            ]
        )
    return [
        f"Per-task success minus {baseline}'s ({which}), percentage points:",
        markdown_table(["task", *(f"{p} − {baseline}" for p in others)], task_rows),
        f"Paired over tasks: the mean of the per-task differences from {baseline} with its 95 % "
        "t-interval (tasks as the sample, n − 1 degrees of freedom), and the tasks above, below "
        f"and level with {baseline}:",
        markdown_table(
            ["policy", "tasks", "mean difference", "95 % t-interval", "better", "worse", "tied"],
            rows,
        ),
    ]


def policy_tables(seeds: dict[int, dict[str, Any]], *, collapsed: dict[str, str]) -> str:
    """The paper's Table 1 layout (MetaWorld: success % per tier and their macro average) or
    Table 2 layout (LIBERO: per suite and their average; suites not evaluated are ``n/a``) for
    every policy, then per-task success with the Wilson 95 % interval: of the one seed, or with
    several seeds, pooled over them after a table of each policy's task-mean success per seed
    (and its mean ± sample std); then, with action_only and another policy, the paired per-task
    differences from action_only (per task, and their mean over tasks with a 95 % t-interval and
    the tasks better, worse and level); last the cost of the first seed's runs (named so with
    several seeds).

    Args:
        seeds: ``{seed: {"results": {policy: results.json}, "runs": {policy: facts}}}``.
        collapsed: ``{policy: note}`` on the encoder behind each latent stream.
    """
    first = seeds[min(seeds)]
    # every policy of any seed (a seed may hold some of them: sessions make policies apart)
    policies = list(dict.fromkeys(p for s in sorted(seeds) for p in seeds[s]["results"]))
    lowest = {p: seeds[min(s for s in seeds if p in seeds[s]["results"])] for p in policies}
    r0 = first["results"][next(iter(first["results"]))]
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
        pooled = {p: pool_task_results([first["results"][p]["tasks"]]) for p in policies}
        per_task += _paired_parts(pooled, policies, sorted(seeds))
    cost = []
    costed = {p: lowest[p]["runs"].get(p, {}) for p in policies}
    with_threads = any("threads" in facts for facts in costed.values())
    for p, facts in costed.items():
        train_s, eval_s = facts.get("wall_s"), facts.get("eval_wall_s")
        samples = facts.get("steps", 0) * facts.get("batch_size", 0)
        episodes = lowest[p]["results"][p]["tasks"]
        episodes = sum(entry["episodes"] for entry in episodes.values())
        threads = facts.get("threads", facts.get("made", {}).get("threads"))
        cost.append(
            [
                p,
                str(facts.get("steps", "n/a")),
                str(facts.get("batch_size", "n/a")),
                *([threads_cell([threads])] if with_threads else []),
                fmt(train_s / 60, 1) if train_s else "n/a",
                fmt(samples / train_s, 0) if train_s and samples else "n/a",
                fmt(eval_s / 60, 1) if eval_s else "n/a",
                fmt(episodes / (eval_s / 60), 1) if eval_s else "n/a",
            ]
        )
    cost_title = (
        f"Cost of the seed {min(seeds)} runs:"
        if all(lowest[p] is first for p in policies)
        else "Cost of each policy's run of its lowest seed:"
    )
    return "\n\n".join(
        [
            markdown_table(header, rows),
            *by_seed,
            _protocol_line(r0, sorted(seeds)),
            *per_task,
            *([cost_title] if len(seeds) > 1 else []),
            markdown_table(
                [
                    "policy",
                    "steps",
                    "batch",
                    *(["training threads"] if with_threads else []),
                    "training (min)",
                    "training samples/s",
                    "evaluation (min)",
                    "episodes/min",
                ],
                cost,
            ),
        ]
    )
