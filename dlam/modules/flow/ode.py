"""The straight flow path of the flow-matching policies and its ODE (paper §3.4, DESIGN §7).

Conventions of the public flow-matching VLAs::

    τ ~ Beta(1.5, 1), scaled into [0.001, 1]
    x_τ = τ · noise + (1 − τ) · x          (τ = 1 is pure noise, τ = 0 the data)
    u   = noise − x                          (the target velocity, constant along the path)

Inference integrates ``dx/dτ = v(x_τ, τ)`` with Euler steps from τ = 1 down to τ = 0
(:func:`euler_integrate`). Training (:class:`dlam.objectives.FlowMatchingLoss`) draws τ with
:func:`sample_flow_time` and regresses :func:`flow_target_velocity` at
:func:`flow_interpolate`.
"""

from __future__ import annotations

from collections.abc import Callable

import torch

__all__ = [
    "euler_integrate",
    "flow_interpolate",
    "flow_target_velocity",
    "sample_flow_time",
]


def sample_flow_time(
    batch: int,
    *,
    alpha: float = 1.5,
    beta: float = 1.0,
    t_min: float = 0.001,
    device: torch.device | str = "cpu",
    generator: torch.Generator | None = None,
) -> torch.Tensor:
    """Flow times ``τ = t_min + (1 − t_min) · Beta(alpha, beta)``, float32 ``[batch]`` in
    ``[t_min, 1]``.

    The Beta draw is the ratio of two Gamma draws (``torch.distributions.Beta`` takes no
    generator), so a seeded ``generator`` makes it reproducible.
    """
    a = torch._standard_gamma(torch.full((batch,), alpha, device=device), generator=generator)
    b = torch._standard_gamma(torch.full((batch,), beta, device=device), generator=generator)
    return t_min + (1.0 - t_min) * a / (a + b)


def _expand_time(tau: torch.Tensor, like: torch.Tensor) -> torch.Tensor:
    """``τ [B]`` reshaped to broadcast against ``like [B, ...]``."""
    if tau.ndim != 1 or tau.shape[0] != like.shape[0]:
        raise ValueError(
            f"flow time has shape {tuple(tau.shape)}; expected [B] with B={like.shape[0]} "
            f"for a tensor of shape {tuple(like.shape)}"
        )
    return tau.view(-1, *([1] * (like.ndim - 1))).to(like.dtype)


def flow_interpolate(x: torch.Tensor, noise: torch.Tensor, tau: torch.Tensor) -> torch.Tensor:
    """``x_τ = τ · noise + (1 − τ) · x``.

    Shape:
        x, noise: ``[B, ...]``; tau: ``[B]``; output ``[B, ...]``.
    """
    t = _expand_time(tau, x)
    return t * noise + (1.0 - t) * x


def flow_target_velocity(x: torch.Tensor, noise: torch.Tensor) -> torch.Tensor:
    """The target velocity ``u = noise − x`` (``[B, ...]``)."""
    return noise - x


def euler_integrate(
    velocity: Callable[[torch.Tensor, torch.Tensor], torch.Tensor],
    noise: torch.Tensor,
    num_steps: int = 10,
) -> torch.Tensor:
    """Integrates ``dx/dτ = velocity(x, τ)`` from τ = 1 (``noise``) to τ = 0 in ``num_steps``
    equal Euler steps: ``x ← x − (1 / num_steps) · velocity(x, τ)``.

    Args:
        velocity: ``(x [B, ...], τ [B]) -> [B, ...]``.
        noise: the starting point ``[B, ...]``.
        num_steps: Euler steps. Defaults to 10.

    Returns:
        ``x_0`` with the shape of ``noise``.
    """
    if num_steps < 1:
        raise ValueError(f"num_steps must be >= 1, got {num_steps}")
    dt = 1.0 / num_steps
    x = noise
    for i in range(num_steps):
        tau = torch.full((x.shape[0],), 1.0 - i * dt, device=x.device, dtype=torch.float32)
        x = x - dt * velocity(x, tau)
    return x
