"""The cells of the results' tables: values across seeds, thread counts, metric getters."""

from __future__ import annotations

import statistics
from collections.abc import Callable, Mapping, Sequence
from typing import Any

from dlam.eval.results.store import Metrics
from dlam.eval.tables import fmt

__all__ = [
    "RECONSTRUCTION_BAND",
    "band_value",
    "by_thread_count",
    "info_value",
    "seed_cell",
    "thread_count_cell",
    "threads_cell",
]

#: The span band of the reconstruction and ablation tables (the paper's 3k–5k).
RECONSTRUCTION_BAND = "3k-5k"


def seed_cell(values: Sequence[float], digits: int = 3, *, signed: bool = False) -> str:
    """``mean ± std`` over seeds (the sample std), the bare value for one seed, ``n/a`` for none."""
    if not values:
        return "n/a"
    mean = statistics.fmean(values)
    if len(values) == 1:
        return fmt(mean, digits, signed=signed)
    return f"{fmt(mean, digits, signed=signed)} ± {fmt(statistics.stdev(values), digits)}"


def band_value(name: str, key: str) -> Callable[[Metrics], Any]:
    """A getter of ``metrics["bands"][name][key]`` (a band mean, e.g. ``("3k-5k", "r_comp")``)."""
    return lambda m: m["bands"][name][key]


def info_value(key: str) -> Callable[[Metrics], Any]:
    """A getter of ``metrics["informativeness"][key]`` (e.g. ``"gap_zero_db_mean"``)."""
    return lambda m: m["informativeness"][key]


def threads_cell(counts: Sequence[Any]) -> str:
    """The distinct CPU thread counts of some runs, ``1`` or ``1, 2`` (``n/a``: none known)."""
    known = sorted({c for c in counts if isinstance(c, int)})
    return ", ".join(str(c) for c in known) if known else "n/a"


def by_thread_count(runs: Sequence[Any], counts: Sequence[Any]) -> dict[Any, list[Any]]:
    """``runs`` grouped by their CPU thread counts ``counts`` (one per run), in first-seen order:
    runs at different counts are never averaged together."""
    groups: dict[Any, list[Any]] = {}
    for run, count in zip(runs, counts, strict=True):
        groups.setdefault(count, []).append(run)
    return groups


def thread_count_cell(
    groups: Mapping[Any, Sequence[Any]], get: Callable[[Any], float], digits: int = 1
) -> str:
    """:func:`seed_cell` of ``get`` over each group of :func:`by_thread_count`: ``"3.3 ± 0.2"``
    for one count, ``"3.3 at 1; 1.7 at 2"`` for several, ``n/a`` for none."""
    parts = {count: seed_cell([get(r) for r in runs], digits) for count, runs in groups.items()}
    if not parts:
        return "n/a"
    if len(parts) == 1:
        return next(iter(parts.values()))
    return "; ".join(f"{text} at {threads_cell([count])}" for count, text in parts.items())
