"""Encoder passes of the evaluation: every pair a window needs, encoded in one batched call."""

from __future__ import annotations

from dataclasses import dataclass

import torch

from dlam.eval.model import EvalModel
from dlam.modules.tokenizer import frames_to_float

__all__ = ["WindowLatents", "encode_windows", "window_pairs"]


def window_pairs(num_segments: int) -> list[tuple[int, int]]:
    """The (source, target) frame slots a window of ``num_segments`` segments needs.

    Slots index the window's frames ``a, a + k, …, a + n k``. The list holds the adjacent pairs
    ``(i − 1, i)``, the direct pairs ``(0, h)`` and the reversed pairs ``(h, 0)``, without repeats.

    Args:
        num_segments: n ≥ 1.

    Returns:
        ``3 n − 1`` pairs.
    """
    if num_segments < 1:
        raise ValueError(f"num_segments must be at least 1, got {num_segments}")
    adjacent = [(i - 1, i) for i in range(1, num_segments + 1)]
    direct = [(0, h) for h in range(2, num_segments + 1)]
    reverse = [(h, 0) for h in range(1, num_segments + 1)]
    return adjacent + direct + reverse


@dataclass
class WindowLatents:
    """Posterior means (and log-variances) of every pair of :func:`window_pairs`.

    Attributes:
        pairs: the encoded (source, target) slots, in order.
        loc: means ``[P, W, K, d]``, float32.
        log_var: log-variances ``[P, W, K, d]``, or ``None`` for point-valued variants.
    """

    pairs: list[tuple[int, int]]
    loc: torch.Tensor
    log_var: torch.Tensor | None

    def __post_init__(self) -> None:
        self._slot = {pair: p for p, pair in enumerate(self.pairs)}

    @property
    def num_segments(self) -> int:
        return max(j for _, j in self.pairs)

    def pair(self, source: int, target: int) -> tuple[torch.Tensor, torch.Tensor | None]:
        """``(loc, log_var)`` of ``source → target``, each ``[W, K, d]`` (log_var may be None)."""
        try:
            p = self._slot[(source, target)]
        except KeyError:
            raise KeyError(f"pair {(source, target)} was not encoded; have {self.pairs}") from None
        return self.loc[p], None if self.log_var is None else self.log_var[p]

    def chain(self, span: int) -> tuple[torch.Tensor, torch.Tensor | None]:
        """The ``span`` adjacent transitions ``0→1, …, span−1→span``, each ``[W, span, K, d]``."""
        parts = [self.pair(i - 1, i) for i in range(1, span + 1)]
        loc = torch.stack([p[0] for p in parts], 1)
        log_var = None if self.log_var is None else torch.stack([p[1] for p in parts], 1)
        return loc, log_var

    def adjacent_loc(self) -> torch.Tensor:
        """Means of all adjacent k-gap transitions ``[W, n, K, d]``."""
        return self.chain(self.num_segments)[0]


@torch.no_grad()
def encode_windows(
    model: EvalModel,
    pixels: torch.Tensor,
    *,
    pairs: list[tuple[int, int]] | None = None,
    batch_size: int = 32,
) -> WindowLatents:
    """Encode every needed pair of every window, ``batch_size`` windows per encoder call.

    Args:
        model: the model under evaluation.
        pixels: uint8 or float ``[W, n + 1, C, H, W]``: frames ``a, a + k, …, a + n k``.

    Keyword Args:
        pairs: the pairs to encode; defaults to :func:`window_pairs` of ``n``.
        batch_size: windows per encoder call. Defaults to 32.

    Returns:
        :class:`WindowLatents` with ``[P, W, K, d]`` tensors (float32).
    """
    if pixels.ndim != 5:
        raise ValueError(f"pixels have shape {tuple(pixels.shape)}; expected [W, n + 1, C, H, W]")
    if pixels.shape[1] < 2:
        raise ValueError(f"windows need at least 2 frames, got {pixels.shape[1]}")
    pairs = pairs if pairs is not None else window_pairs(pixels.shape[1] - 1)
    device = model.device
    locs, log_vars = [], []
    for start in range(0, pixels.shape[0], batch_size):
        frames = frames_to_float(pixels[start : start + batch_size].to(device))
        with model.network_context(device):
            out = model.encoder.encode_pairs(frames, pairs)
        locs.append(out.loc.float().cpu())
        log_vars.append(out.log_var.float().cpu())
    loc = torch.cat(locs, 1)
    log_var = torch.cat(log_vars, 1) if model.variant.distributional else None
    return WindowLatents(list(pairs), loc, log_var)
