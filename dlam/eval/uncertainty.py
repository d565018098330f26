"""How σ ranks against a known per-window uncertainty (the synthetic videos with a level).

:func:`spearman` is the rank correlation with tied values given their average rank (what
``scipy.stats.spearmanr`` computes), written here so the evaluation needs no SciPy.
"""

from __future__ import annotations

import math
from typing import Any

import torch

__all__ = ["average_ranks", "spearman", "uncertainty_report"]


def average_ranks(values: torch.Tensor) -> torch.Tensor:
    """1-based ranks of the flattened ``values`` (float64), ties sharing their average rank."""
    x = values.detach().double().flatten()
    order = torch.argsort(x, stable=True)
    _, inverse, counts = torch.unique_consecutive(x[order], return_inverse=True, return_counts=True)
    last = counts.cumsum(0).double()  # the rank of each group's last member
    first = last - counts.double() + 1
    ranks = torch.empty_like(x)
    ranks[order] = ((first + last) / 2)[inverse]
    return ranks


def spearman(x: torch.Tensor, y: torch.Tensor) -> float:
    """Spearman's rank correlation of two equal-length samples, ties by average ranks.

    Pairs with a non-finite member are dropped. Returns NaN when fewer than two pairs remain or
    either sample is constant (the correlation is undefined).
    """
    x, y = x.detach().double().flatten(), y.detach().double().flatten()
    if x.shape != y.shape:
        raise ValueError(f"spearman needs samples of one length, got {x.numel()} and {y.numel()}")
    keep = x.isfinite() & y.isfinite()
    x, y = x[keep], y[keep]
    if x.numel() < 2:
        return math.nan
    rx, ry = average_ranks(x), average_ranks(y)
    rx, ry = rx - rx.mean(), ry - ry.mean()
    denominator = (rx.square().sum() * ry.square().sum()).sqrt()
    if float(denominator) == 0.0:
        return math.nan
    return float((rx * ry).sum() / denominator)


def uncertainty_report(
    sigma: torch.Tensor,
    true_uncertainty: torch.Tensor,
    *,
    displacement: torch.Tensor | None = None,
) -> dict[str, Any]:
    """The ground-truth entries of the variance report.

    Args:
        sigma: ``[W]`` each window's σ (the mean of exp(ℓ/2) over its k-gap transitions, tokens
            and dimensions).
        true_uncertainty: ``[W]`` each window's known uncertainty.

    Keyword Args:
        displacement: ``[W, n, 2]`` the windows' known k-gap displacements, or ``None``; with it,
            σ's rank correlation with the mean displacement length is reported as well (a σ that
            follows how far the frame moved can rank with a motion level without tracking it).

    Returns:
        ``true_uncertainty_spearman`` (NaN when undefined), ``sigma_by_level`` (columns
        ``level``, ``sigma_mean``, ``sigma_std``, ``num_windows``, one row per distinct level in
        increasing order) and, with ``displacement``, ``sigma_displacement_spearman``.
    """
    sigma = sigma.detach().double().flatten()
    truth = true_uncertainty.detach().double().flatten()
    if sigma.shape != truth.shape:
        raise ValueError(f"{sigma.numel()} window σ for {truth.numel()} true uncertainties")
    levels = truth.unique(sorted=True)
    by_level: dict[str, list[Any]] = {
        "level": [],
        "sigma_mean": [],
        "sigma_std": [],
        "num_windows": [],
    }
    for level in levels:
        values = sigma[truth == level]
        by_level["level"].append(round(float(level), 6))
        by_level["sigma_mean"].append(float(values.mean()))
        by_level["sigma_std"].append(float(values.std()) if values.numel() > 1 else 0.0)
        by_level["num_windows"].append(int(values.numel()))
    out: dict[str, Any] = {
        "true_uncertainty_spearman": spearman(sigma, truth),
        "sigma_by_level": by_level,
    }
    if displacement is not None:
        length = displacement.detach().double().norm(dim=-1).mean(-1)
        out["sigma_displacement_spearman"] = spearman(sigma, length)
    return out
