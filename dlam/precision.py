"""The numeric precision of network passes, chosen from the hardware.

Every recipe and benchmark takes one setting, ``precision: auto | bf16 | fp32``:

- ``auto`` (the default) runs bf16 autocast only where the device multiplies bf16 natively: CUDA
  devices with native bf16 (compute capability 8.0 and newer) and CPUs with AMX or AVX512-BF16.
  Everywhere else it runs fp32. On an AVX2-only CPU (most laptops, many servers) a bf16 matmul is
  emulated and was measured about 90x slower than fp32 (1 vs 88 GFLOP/s per core); with AMX it is
  6-8x faster than fp32.
- ``bf16`` forces autocast; on a device without native bf16 it still runs, after a warning that
  gives the slowdown measured on the CPU it runs on.
- ``fp32`` disables autocast.

Losses and the distributional arithmetic stay fp32 under autocast either way (see
:mod:`dlam.modules.operators`). The choice and its reason are logged once and recorded in run
information, metrics files and checkpoints (:meth:`Precision.describe`).

Examples:
    >>> precision = resolve_precision("auto", "cpu")
    >>> with precision.autocast():
    ...     loss = model(batch)
    >>> precision.describe()  # {"requested": "auto", "precision": "fp32", "reason": "...", ...}
"""

from __future__ import annotations

import contextlib
import logging
import statistics
import time
import warnings
from dataclasses import dataclass
from typing import Any

import torch

__all__ = [
    "PRECISIONS",
    "Bf16Support",
    "Precision",
    "bf16_support",
    "bf16_slowdown",
    "cpu_features",
    "resolve_precision",
    "slow_bf16_message",
]

log = logging.getLogger(__name__)

#: Accepted values of every ``precision`` setting.
PRECISIONS = ("auto", "bf16", "fp32")


@dataclass(frozen=True)
class Bf16Support:
    """Whether a device multiplies bf16 natively, and what torch reported to decide it.

    Attributes:
        native: bf16 matmuls run in hardware (autocast pays off).
        reason: the reported features, in words (e.g. ``"CPU capability AVX2, no AMX, no
            AVX512-BF16"``).
    """

    native: bool
    reason: str


#: The CPU features that multiply bf16 natively: :func:`cpu_features` key -> name.
_NATIVE_BF16_FEATURES = {"amx": "AMX", "avx512_bf16": "AVX512-BF16"}


def cpu_features() -> dict[str, Any]:
    """What torch reports about this CPU: ``capability`` (``"AVX2"``, ``"AVX512"``, ...),
    ``amx`` and ``avx512_bf16``."""
    return {
        "capability": torch.backends.cpu.get_cpu_capability(),
        "amx": bool(torch.cpu._is_amx_tile_supported()),
        "avx512_bf16": bool(torch.cpu._is_avx512_bf16_supported()),
    }


def bf16_support(device: str | torch.device = "cpu") -> Bf16Support:
    """Whether ``device`` multiplies bf16 natively (CPU: AMX or AVX512-BF16; CUDA: native bf16).

    Args:
        device: ``"cpu"``, ``"cuda"``, ``"cuda:N"`` or a :class:`torch.device`.
    """
    device = torch.device(device)
    if device.type == "cuda":
        index = device.index if device.index is not None else torch.cuda.current_device()
        name = torch.cuda.get_device_name(index)
        major, minor = torch.cuda.get_device_capability(index)
        native = torch.cuda.is_bf16_supported(including_emulation=False)
        kind = "native bf16" if native else "no native bf16"
        return Bf16Support(native, f"CUDA {name} (compute capability {major}.{minor}): {kind}")
    if device.type == "cpu":
        features = cpu_features()
        found = [name for key, name in _NATIVE_BF16_FEATURES.items() if features[key]]
        missing = [f"no {name}" for key, name in _NATIVE_BF16_FEATURES.items() if not features[key]]
        reason = ", ".join([f"CPU capability {features['capability']}", *found, *missing])
        return Bf16Support(bool(found), reason)
    return Bf16Support(False, f"{device.type} device: bf16 autocast not assumed native")


def bf16_slowdown(size: int = 256, repeats: int = 3) -> float:
    """Measured ``bf16 time / fp32 time`` of a ``size``-square CPU matmul on one thread (a ~0.2 s
    probe on a CPU without native bf16; larger than 1 means bf16 is slower)."""

    def seconds(dtype: torch.dtype) -> float:
        a = torch.randn(size, size).to(dtype)
        b = torch.randn(size, size).to(dtype)
        torch.mm(a, b)  # warm-up
        times = []
        for _ in range(repeats):
            start = time.perf_counter()
            torch.mm(a, b)
            times.append(time.perf_counter() - start)
        return statistics.median(times)

    threads = torch.get_num_threads()
    torch.set_num_threads(1)  # one thread: a spinning second thread on a busy core skews fp32
    try:
        return seconds(torch.bfloat16) / max(seconds(torch.float32), 1e-9)
    finally:
        torch.set_num_threads(threads)


@dataclass(frozen=True)
class Precision:
    """A resolved precision: what was asked, what runs, on which device, and why.

    Attributes:
        requested: the setting as given (``"auto"``, ``"bf16"`` or ``"fp32"``).
        name: what runs: ``"bf16"`` (autocast) or ``"fp32"``.
        device_type: the autocast device type (``"cpu"``, ``"cuda"``).
        reason: why, in words (the device's bf16 support, or the explicit request).
    """

    requested: str
    name: str
    device_type: str
    reason: str

    @property
    def bf16(self) -> bool:
        """Whether network passes run under bf16 autocast."""
        return self.name == "bf16"

    def autocast(self) -> contextlib.AbstractContextManager:
        """``torch.autocast(device_type, bfloat16)`` under bf16, else a no-op context."""
        if not self.bf16:
            return contextlib.nullcontext()
        return torch.autocast(self.device_type, dtype=torch.bfloat16)

    def describe(self) -> dict[str, str]:
        """The record of the choice for run information, metrics and checkpoints."""
        return {
            "requested": self.requested,
            "precision": self.name,
            "device": self.device_type,
            "reason": self.reason,
        }

    def __str__(self) -> str:
        # an explicit request's reason already starts with "requested <name>"
        if self.requested == "auto":
            return f"precision={self.name} (requested auto: {self.reason})"
        return f"precision={self.name} ({self.reason})"


def resolve_precision(
    requested: str = "auto",
    device: str | torch.device = "cpu",
    *,
    announce: bool = True,
) -> Precision:
    """Resolve a ``precision`` setting on ``device``.

    Args:
        requested: ``"auto"``, ``"bf16"`` or ``"fp32"``.
        device: where the network passes run.

    Keyword Args:
        announce: log the choice (INFO) and, for ``bf16`` without native support, warn with the
            slowdown measured on this CPU. Pass ``False`` in worker processes and inner loops.

    Raises:
        ValueError: ``requested`` is not one of :data:`PRECISIONS`.

    Examples:
        >>> resolve_precision("auto", "cpu").name  # on an AVX2-only CPU
        'fp32'
    """
    if requested not in PRECISIONS:
        raise ValueError(f"precision={requested!r}; expected one of {PRECISIONS}")
    device = torch.device(device)
    if requested == "fp32":
        precision = Precision("fp32", "fp32", device.type, "requested fp32")
    else:
        support = bf16_support(device)
        if requested == "auto":
            name = "bf16" if support.native else "fp32"
            verdict = "native bf16" if support.native else "bf16 not native"
            precision = Precision("auto", name, device.type, f"{verdict}: {support.reason}")
        else:
            precision = Precision("bf16", "bf16", device.type, f"requested bf16: {support.reason}")
            if not support.native and announce:
                _warn_slow_bf16(device)
    if announce:
        log.info("%s", precision)
    return precision


def slow_bf16_message(device: str | torch.device = "cpu") -> str | None:
    """Why bf16 on ``device`` will be slow, with the slowdown measured on this CPU
    (:func:`bf16_slowdown`), or ``None`` where bf16 is native."""
    device = torch.device(device)
    support = bf16_support(device)
    if support.native:
        return None
    if device.type == "cpu":
        slower = f"a bf16 matmul measured {bf16_slowdown():.0f}x slower than fp32 here"
    else:
        slower = "bf16 is emulated there"
    return (
        f"precision=bf16 on a device without native bf16 ({support.reason}): {slower}; "
        "precision=auto or precision=fp32 runs in fp32"
    )


def _warn_slow_bf16(device: torch.device) -> None:
    message = slow_bf16_message(device)
    if message is not None:
        warnings.warn(message, RuntimeWarning, stacklevel=3)
