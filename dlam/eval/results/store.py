"""The results store: one folder per experiment under ``docs/results/``, and the pages.

A *benchmark* folder (written by ``python -m dlam.recipes.results``) holds ``run_info.json``
(commit, hardware, the exact overrides), one ``seed<s>.json`` per seed — ``{"metrics": {variant:
metrics.json}, "runs": {variant: {"wall_s", "steps", "batch_size", "loc_abs_mean"}}}`` — and the
PNG figures of the first seed; a policy folder one ``seed<s>.json`` of ``{"results": {policy:
results.json}, "runs": {policy: facts}}``. Every experiment has a page of its own,
``docs/results/<name>.md``, except those that ``dlam/configs/experiment/_pages.yaml`` gathers on
a shared page (:func:`load_pages`).
"""

from __future__ import annotations

import json
import math
import statistics
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from omegaconf import OmegaConf

from dlam.experiments import experiment_folder

__all__ = [
    "ABLATION_VARIANTS",
    "VARIANT_FIELDS",
    "Benchmark",
    "Metrics",
    "Page",
    "SeedRun",
    "is_finite",
    "load_benchmark",
    "load_pages",
    "load_policy_store",
    "page_of",
    "seed_mean",
]

Metrics = dict[str, Any]

#: The paper's Table 3 rows, in its order.
ABLATION_VARIANTS = ("dlam_no_relations", "dlam_mean_only", "dlam_rho0", "dlam")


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
