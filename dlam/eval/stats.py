"""Per-window aggregation: every diagnostic is computed per window, then summarized here; and the
t-interval of a mean over a few paired differences (the results pages' per-task comparisons)."""

from __future__ import annotations

import math
import statistics
from collections.abc import Sequence

import torch

__all__ = ["Summary", "band_mean", "mean_t95", "summarize", "t975"]

#: Student's t quantile t(0.975; df) for df = 1..30 (four decimals); beyond, :func:`t975` expands.
_T975 = (
    12.7062, 4.3027, 3.1824, 2.7764, 2.5706, 2.4469, 2.3646, 2.3060, 2.2622, 2.2281,
    2.2010, 2.1788, 2.1604, 2.1448, 2.1314, 2.1199, 2.1098, 2.1009, 2.0930, 2.0860,
    2.0796, 2.0739, 2.0687, 2.0639, 2.0595, 2.0555, 2.0518, 2.0484, 2.0452, 2.0423,
)  # fmt: skip
_Z975 = 1.959963984540054

#: ``{"mean", "std", "stderr", "count"}``: floats for a ``[W]`` input, lists for ``[W, H]``.
Summary = dict[str, float | list[float] | int | list[int]]


def _to_python(x: torch.Tensor) -> float | list[float] | int | list[int]:
    return x.tolist() if x.ndim else x.item()


def summarize(values: torch.Tensor) -> Summary:
    """Mean, standard deviation and standard error over the window dimension, skipping NaNs.

    Args:
        values: ``[W]`` or ``[W, H]`` per-window values (NaN marks a window without a value,
            e.g. an empty change region).

    Returns:
        ``{"mean", "std", "stderr", "count"}``: floats for ``[W]``, lists of H for ``[W, H]``.
        ``std`` is the unbiased sample std (0 with one window); all NaN where no window counts.
    """
    if values.ndim not in (1, 2):
        raise ValueError(f"values have shape {tuple(values.shape)}; expected [W] or [W, H]")
    values = values.double()
    valid = ~values.isnan()
    count = valid.sum(0)
    filled = torch.where(valid, values, torch.zeros_like(values))
    mean = filled.sum(0) / count.clamp_min(1)
    sq = torch.where(valid, (values - mean).pow(2), torch.zeros_like(values)).sum(0)
    std = (sq / (count - 1).clamp_min(1)).sqrt()
    stderr = std / count.clamp_min(1).double().sqrt()
    nan = torch.full_like(mean, math.nan)
    empty = count == 0
    return {
        "mean": _to_python(torch.where(empty, nan, mean)),
        "std": _to_python(torch.where(empty, nan, std)),
        "stderr": _to_python(torch.where(empty, nan, stderr)),
        "count": _to_python(count),
    }


def band_mean(per_span: list[float], spans: list[int], band: tuple[int, int]) -> float:
    """Average of a per-span curve over the spans ``band[0] ≤ h ≤ band[1]`` (in segments).

    Args:
        per_span: one value per entry of ``spans``.
        spans: the spans, in segments.
        band: inclusive ``(first, last)`` span.

    Returns:
        The mean, or NaN when no span of the curve lies in the band.
    """
    picked = [v for v, h in zip(per_span, spans, strict=True) if band[0] <= h <= band[1]]
    return sum(picked) / len(picked) if picked else math.nan


def t975(df: int) -> float:
    """Student's t quantile of probability 0.975 with ``df`` degrees of freedom (the half-width
    factor of a two-sided 95 % interval): a table to 30, then the Cornish-Fisher expansion around
    the normal quantile (error below 1e-5 there).

    Raises:
        ValueError: ``df`` < 1.
    """
    if df < 1:
        raise ValueError(f"need df >= 1, got {df}")
    if df <= len(_T975):
        return _T975[df - 1]
    z, v = _Z975, float(df)
    return (
        z
        + (z**3 + z) / (4 * v)
        + (5 * z**5 + 16 * z**3 + 3 * z) / (96 * v**2)
        + (3 * z**7 + 19 * z**5 + 17 * z**3 - 15 * z) / (384 * v**3)
    )


def mean_t95(values: Sequence[float]) -> tuple[float, float, float]:
    """The mean of ``values`` and its two-sided 95 % t-interval, ``mean ± t975(n − 1) · s / √n``
    (``s`` the sample standard deviation): the interval of a mean of paired differences whose
    units (tasks) are taken as a sample.

    Returns:
        ``(mean, low, high)``: NaN bounds with fewer than two values, all NaN with none.
    """
    n = len(values)
    if n == 0:
        return math.nan, math.nan, math.nan
    mean = math.fsum(values) / n
    if n < 2:
        return mean, math.nan, math.nan
    half = t975(n - 1) * statistics.stdev(values) / math.sqrt(n)
    return mean, mean - half, mean + half
