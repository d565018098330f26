"""Gaussian head: the encoder's raw outputs to a diagonal-Gaussian transition (or a point)."""

from __future__ import annotations

from typing import Literal

import torch
from torch import nn

__all__ = ["GaussianHead", "HeadMode", "HEAD_MODES"]

HeadMode = Literal["gaussian", "deterministic", "fixed_sigma"]
HEAD_MODES: tuple[str, ...] = ("gaussian", "deterministic", "fixed_sigma")


class GaussianHead(nn.Module):
    """ℓ = clip(ℓ̃, ℓ_min, ℓ_max), σ = exp(ℓ / 2).

    Modes:
        - ``"gaussian"``: the DLAM posterior.
        - ``"fixed_sigma"``: σ ≡ 1 (ℓ ≡ 0), for ``dlam_mean_only``.
        - ``"deterministic"``: a point embedding (``lam``, ``alam``); ``log_var`` is returned as
          zeros so that downstream code keeps one layout, and no loss of those variants reads it.

    Keyword Args:
        mode (str): one of :data:`HEAD_MODES`. Defaults to ``"gaussian"``.
        log_var_min (float): ℓ_min. Defaults to -10.
        log_var_max (float): ℓ_max. Defaults to 2.

    Shape:
        loc, raw_log_var ``[B, K, d]`` → loc, log_var ``[B, K, d]`` (float32).
    """

    def __init__(
        self, *, mode: HeadMode = "gaussian", log_var_min: float = -10.0, log_var_max: float = 2.0
    ) -> None:
        super().__init__()
        if mode not in HEAD_MODES:
            raise ValueError(f"mode={mode!r}; expected one of {HEAD_MODES}")
        if not log_var_min < log_var_max:
            raise ValueError(f"log_var_min={log_var_min} must be below log_var_max={log_var_max}")
        self.mode = mode
        self.log_var_min = log_var_min
        self.log_var_max = log_var_max

    @property
    def is_distributional(self) -> bool:
        return self.mode != "deterministic"

    def forward(
        self, loc: torch.Tensor, raw_log_var: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor]:
        loc = loc.float()
        if self.mode == "gaussian":
            log_var = raw_log_var.float().clamp(self.log_var_min, self.log_var_max)
        else:
            log_var = torch.zeros_like(loc)
        return loc, log_var

    def extra_repr(self) -> str:
        return f"mode={self.mode}, log_var_min={self.log_var_min}, log_var_max={self.log_var_max}"
