"""Timing helpers shared by the ``dlam.bench`` subcommands (CPU, shared machines).

Benchmarks often share the machine with other jobs, so every benchmark times the things it
compares in alternation, repeats them, and reports medians.
"""

from __future__ import annotations

import os
import platform
import statistics
import time
from collections.abc import Callable

import torch

from dlam.precision import cpu_features

__all__ = [
    "bounded_peak_size",
    "cpu_kind",
    "cpu_name",
    "machine_line",
    "matmul_peak_gflops",
    "set_threads",
    "time_call",
]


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


def bounded_peak_size(
    dtype: torch.dtype, *, max_size: int = 2048, call_budget_s: float = 0.25, start: int = 256
) -> int:
    """The largest power-of-two side (``start`` ... ``max_size``) whose ``dtype`` matmul takes at
    most ``call_budget_s``, found by timing one matmul per size.

    It keeps :func:`matmul_peak_gflops` bounded where ``dtype`` is slow: on an AVX2-only CPU a
    bf16 matmul runs near 1 GFLOP/s, so a ``2048`` side (17 GFLOP) would take about 17 s a call;
    there the side stops at 512. Where the dtype is fast the side reaches ``max_size``.
    """
    if start > max_size:
        return max_size
    size = start
    while size * 2 <= max_size:
        a = torch.randn(size, size).to(dtype)
        torch.mm(a, a)  # first call: allocation and kernel selection
        if time_call(lambda a=a: torch.mm(a, a)) * 8 > call_budget_s:  # twice the side: 8x
            break
        size *= 2
    return size


def cpu_name() -> str:
    """The CPU's model name (``/proc/cpuinfo``; else :func:`platform.processor`)."""
    try:
        with open("/proc/cpuinfo") as info:
            for line in info:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def machine_line() -> str:
    """The first line of every benchmark printout: which CPU the timings below come from
    (model name, core count, torch's capability, AMX / AVX512-BF16)."""
    features = cpu_features()
    return (
        f"cpu={cpu_name()!r} cores={os.cpu_count()} capability={features['capability']} "
        f"amx={features['amx']} avx512_bf16={features['avx512_bf16']}"
    )


def cpu_kind() -> str:
    """A short name of this CPU's matmul hardware: ``"amx"``, ``"avx512_bf16"``, or torch's
    capability in lower case (``"avx2"``, ``"avx512"``, ...): the folder name of benchmark
    printouts, which are comparable only within one kind."""
    features = cpu_features()
    if features["amx"]:
        return "amx"
    if features["avx512_bf16"]:
        return "avx512_bf16"
    return str(features["capability"]).lower()
