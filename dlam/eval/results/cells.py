"""The cells of the results' tables: values across seeds, thread counts, metric getters."""

from __future__ import annotations

import statistics
from collections.abc import Callable, Sequence
from typing import Any

from dlam.eval.results.store import Metrics
from dlam.eval.tables import fmt

__all__ = ["RECONSTRUCTION_BAND", "band_value", "info_value", "seed_cell", "threads_cell"]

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
