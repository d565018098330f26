"""Timing helpers shared by the ``dlam.bench`` subcommands (CPU, shared machines).

The machines this project runs on are shared, so every benchmark times the things it compares in
alternation, repeats them, and reports medians.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable

import torch

__all__ = ["matmul_peak_gflops", "set_threads", "time_call"]


def set_threads(threads: int | None) -> int:
    """Set the intra-op thread count (``None`` keeps the current one) and return it."""
    if threads is not None:
        if threads < 1:
            raise ValueError(f"threads must be >= 1, got {threads}")
        torch.set_num_threads(threads)
    return torch.get_num_threads()


def time_call(fn: Callable[[], object]) -> float:
    """Wall-clock seconds of one call of ``fn``."""
    start = time.perf_counter()
    fn()
    return time.perf_counter() - start


def matmul_peak_gflops(
    size: int = 2048, *, repeats: int = 5, warmup: int = 2, dtype: torch.dtype = torch.bfloat16
) -> float:
    """Median GFLOP/s of ``size x size`` by ``size x size`` matmuls in ``dtype``.

    Args:
        size: the square side.

    Keyword Args:
        repeats: timed matmuls (the median is returned).
        warmup: untimed matmuls first.
        dtype: the operand dtype. Defaults to bf16 (the AMX path).
    """
    a = torch.randn(size, size).to(dtype)
    b = torch.randn(size, size).to(dtype)
    out = torch.empty(size, size, dtype=dtype)
    for _ in range(warmup):
        torch.mm(a, b, out=out)
    seconds = statistics.median(time_call(lambda: torch.mm(a, b, out=out)) for _ in range(repeats))
    return 2 * size**3 / seconds / 1e9
