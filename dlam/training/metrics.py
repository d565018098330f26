"""Running means of scalar training metrics, reduced once per log interval (no per-step sync)."""

from __future__ import annotations

from collections.abc import Callable, Mapping

import torch
from tensordict import TensorDictBase

__all__ = ["MetricMeter"]


class MetricMeter:
    """Sums detached scalar metrics on their device and averages them when asked.

    :meth:`update` only adds tensors (no host sync); :meth:`compute` moves the sums to the host
    once. Its state is part of a checkpoint, so a run resumed mid-interval logs the same means as
    an uninterrupted one.

    Keyword Args:
        reduce (callable, optional): an in-place sum over processes (DDP all-reduce) applied to
            the ``[M + 1]`` vector of sums and count before averaging.
    """

    def __init__(self, *, reduce: Callable[[torch.Tensor], None] | None = None) -> None:
        self.reduce = reduce
        self.names: list[str] | None = None
        self.sums: torch.Tensor | None = None
        self.count = 0

    def update(self, metrics: TensorDictBase | Mapping[str, torch.Tensor]) -> None:
        """Add one step of scalar metrics (every step must carry the same names)."""
        names = sorted(metrics.keys())
        if self.names is None:
            self.names = names
        elif names != self.names:
            raise ValueError(f"metric names changed from {self.names} to {names}")
        values = torch.stack([metrics[n].detach().float().reshape(()) for n in self.names])
        self.sums = values if self.sums is None else self.sums + values
        self.count += 1

    def compute(self) -> dict[str, float]:
        """Means since the last :meth:`reset` over all steps (and processes); ``{}`` if empty."""
        if self.sums is None or self.names is None:
            return {}
        vector = torch.cat([self.sums, self.sums.new_tensor([float(self.count)])])
        if self.reduce is not None:
            self.reduce(vector)
        values = vector.tolist()
        total = values[-1]
        return {name: value / total for name, value in zip(self.names, values[:-1], strict=True)}

    def reset(self) -> None:
        self.sums = None
        self.count = 0

    def state_dict(self) -> dict:
        return {
            "names": list(self.names or []),
            "sums": None if self.sums is None else self.sums.detach().cpu(),
            "count": self.count,
        }

    def load_state_dict(self, state: Mapping, *, device: torch.device | str = "cpu") -> None:
        self.names = list(state["names"]) or None
        self.sums = None if state["sums"] is None else state["sums"].to(device)
        self.count = int(state["count"])
