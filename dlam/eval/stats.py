"""Per-window aggregation: every diagnostic is computed per window, then summarized here."""

from __future__ import annotations

import math

import torch

__all__ = ["Summary", "band_mean", "summarize"]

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
