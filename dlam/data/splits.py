"""Deterministic train / held-out split of episodes, stratified per task."""

from __future__ import annotations

import math
from collections.abc import Sequence

import torch

__all__ = ["assign_splits", "check_heldout_fraction"]


def _shuffled(items: list[int], generator: torch.Generator) -> list[int]:
    order = torch.randperm(len(items), generator=generator).tolist()
    return [items[i] for i in order]


def check_heldout_fraction(heldout_fraction: float) -> float:
    """Returns ``heldout_fraction`` if it lies in ``[0, 1)``, else raises ``ValueError``."""
    if not 0.0 <= heldout_fraction < 1.0:
        raise ValueError(f"heldout_fraction must lie in [0, 1), got {heldout_fraction!r}.")
    return float(heldout_fraction)


def assign_splits(tasks: Sequence[str], *, heldout_fraction: float, seed: int = 0) -> list[str]:
    """Assigns each episode to ``"train"`` or ``"heldout"``.

    Each task holds out ``round(n_task * heldout_fraction)`` of its episodes, chosen at random;
    when that rounding leaves the total below ``round(n * heldout_fraction)`` (e.g. one episode
    per task), the remainder is drawn from the remaining training episodes of all tasks. With a
    positive fraction and at least two episodes, at least one episode is held out and one is
    kept for training. The result depends only on ``tasks``, ``heldout_fraction`` and ``seed``.

    Args:
        tasks (sequence of str): the task of each episode, in episode-id order.

    Keyword Args:
        heldout_fraction (float): fraction of episodes to hold out, in ``[0, 1)``.
        seed (int, optional): seed of the draw. Defaults to ``0``.

    Returns:
        One split name per episode.

    Examples:
        >>> assign_splits(["a"] * 4 + ["b"] * 4, heldout_fraction=0.25, seed=0).count("heldout")
        2
    """
    check_heldout_fraction(heldout_fraction)
    n = len(tasks)
    splits = ["train"] * n
    if n < 2 or heldout_fraction == 0.0:
        return splits
    generator = torch.Generator().manual_seed(int(seed))
    by_task: dict[str, list[int]] = {}
    for episode, task in enumerate(tasks):
        by_task.setdefault(task, []).append(episode)
    heldout: list[int] = []
    for episodes in by_task.values():
        count = math.floor(len(episodes) * heldout_fraction + 0.5)
        heldout.extend(_shuffled(episodes, generator)[:count])
    target = min(max(1, math.floor(n * heldout_fraction + 0.5)), n - 1)
    chosen = set(heldout)
    if len(chosen) < target:
        rest = _shuffled([e for e in range(n) if e not in chosen], generator)
        chosen.update(rest[: target - len(chosen)])
    elif len(chosen) > n - 1:
        chosen = set(sorted(chosen)[: n - 1])
    for episode in chosen:
        splits[episode] = "heldout"
    return splits
