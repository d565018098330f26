"""Relation probes of the transition diagnostics (DESIGN §6)."""

from __future__ import annotations

import torch

__all__ = ["length_aware_compose", "symmetric_residual"]


def length_aware_compose(z: torch.Tensor) -> torch.Tensor:
    """The length-aware probe ``C_h(z_{1:h}) = (1 / √h) Σ_i z_i``.

    Args:
        z: ``[..., h, K, d]`` — a chain of h adjacent transitions.

    Returns:
        ``[..., K, d]``.
    """
    if z.ndim < 3:
        raise ValueError(f"z has shape {tuple(z.shape)}; expected [..., h, K, d]")
    h = z.shape[-3]
    return z.sum(-3) / h**0.5


def symmetric_residual(x: torch.Tensor, y: torch.Tensor, eps: float = 1e-8) -> torch.Tensor:
    """``R_sym(x, y) = mean|x − y| / (½ (mean|x| + mean|y|) + ε)``, one value per leading element.

    Args:
        x, y: ``[B, ...]`` of the same shape.
        eps: ε.

    Returns:
        ``[B]``. 0 when ``x = y``; 2 when ``y = −x``; scale-free, so shrinking both does not help.
    """
    if x.shape != y.shape:
        raise ValueError(f"x {tuple(x.shape)} and y {tuple(y.shape)} must have the same shape")
    x, y = x.float().flatten(1), y.float().flatten(1)
    scale = 0.5 * (x.abs().mean(-1) + y.abs().mean(-1))
    return (x - y).abs().mean(-1) / (scale + eps)
