"""Held Gaussian action noise for scripted experts: motion that a frame does not reveal.

A scripted expert is a function of the state, so the motion over a frame gap follows largely
from the current frame. Gaussian noise added to its actions makes the motion less predictable,
as an operator's is; white noise averages out over a gap of k steps (its sum grows like √k, the
expert's motion like k), so each draw can be held for several steps, which moves the arm off the
expert's path in a direction the current frame does not show. A closed-loop expert corrects the
drift afterwards. The noise has its own seeded generator, so rollouts repeat.
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase
from tensordict.utils import NestedKey

from dlam.keys import ACTION_KEY

__all__ = ["HeldGaussianNoise", "NoisyExpert"]


class HeldGaussianNoise:
    """Gaussian noise of a given standard deviation (per action dimension or one for all),
    each draw reused for ``hold_steps`` consecutive calls.

    A draw is renewed when it has been used ``hold_steps`` times or when the requested shape
    changes. Drawn from ``torch.randn(shape, generator=...)`` with the generator seeded by
    ``seed``, then multiplied by ``std``.

    Args:
        std: the standard deviation: a float, or one per action dimension (broadcast against
            the last dimension of the action).

    Keyword Args:
        hold_steps: how many consecutive calls reuse one draw (1: white noise). Defaults to ``1``.
        seed: seed of the generator. Defaults to ``0``.

    Raises:
        ValueError: on a negative standard deviation or a ``hold_steps`` below 1.

    Examples:
        >>> noise = HeldGaussianNoise(0.1, hold_steps=2, seed=0)
        >>> a, b, c = (noise(torch.Size([3])) for _ in range(3))
        >>> bool((a == b).all()), bool((b == c).all())
        (True, False)
    """

    def __init__(self, std: float | Sequence[float], *, hold_steps: int = 1, seed: int = 0) -> None:
        self.std = torch.as_tensor(std, dtype=torch.float32)
        if self.std.ndim > 1:
            raise ValueError(
                f"std must be a number or a list of numbers, got shape {self.std.shape}."
            )
        if (self.std < 0).any():
            raise ValueError(f"noise_std must be non-negative, got {std}.")
        if hold_steps < 1:
            raise ValueError(f"noise_hold_steps must be at least 1, got {hold_steps}.")
        self.hold_steps = int(hold_steps)
        self.seed = int(seed)
        self._generator = torch.Generator().manual_seed(self.seed)
        self._draw: torch.Tensor | None = None
        self._age = 0

    @property
    def active(self) -> bool:
        """Whether any dimension gets noise (``std > 0``)."""
        return bool((self.std > 0).any())

    def reset(self, seed: int | None = None) -> None:
        """Restarts the generator (from ``seed``, else from the constructor's seed)."""
        self._generator.manual_seed(self.seed if seed is None else int(seed))
        self._draw = None

    def __call__(self, shape: torch.Size) -> torch.Tensor:
        """The noise of one call: ``float32`` of ``shape`` (its last dimension the action's)."""
        if self._draw is None or self._draw.shape != shape or self._age >= self.hold_steps:
            self._draw = torch.randn(shape, generator=self._generator)
            self._age = 0
        self._age += 1
        return self.std * self._draw

    def __repr__(self) -> str:
        std = self.std.item() if self.std.ndim == 0 else self.std.tolist()
        return f"{type(self).__name__}(std={std}, hold_steps={self.hold_steps}, seed={self.seed})"


class NoisyExpert(TensorDictModuleBase):
    """Any expert module with :class:`HeldGaussianNoise` added to its action, then clipped.

    Keys: the expert's; its ``out_keys[0]`` (the action, float ``[*B, A]``) is replaced by
    ``clip(action + noise, low, high)``.

    Args:
        expert: the expert (a tensordict module writing the action).
        noise: the noise.

    Keyword Args:
        low: lower action bound. Defaults to ``-1.0``.
        high: upper action bound. Defaults to ``1.0``.
        action_key: the key the noise is added to. Defaults to the expert's first out key,
            else :data:`dlam.keys.ACTION_KEY`.

    Examples:
        >>> expert = NoisyExpert(LiberoPickPlaceExpert.from_env(env),
        ...                      HeldGaussianNoise([0.1, 0.1, 0.1, 0, 0, 0, 0], hold_steps=10))
    """

    def __init__(
        self,
        expert: TensorDictModuleBase,
        noise: HeldGaussianNoise,
        *,
        low: float = -1.0,
        high: float = 1.0,
        action_key: NestedKey | None = None,
    ) -> None:
        super().__init__()
        self.expert, self.noise = expert, noise
        self.low, self.high = float(low), float(high)
        out_keys = list(getattr(expert, "out_keys", None) or [ACTION_KEY])
        self.action_key = out_keys[0] if action_key is None else action_key
        self.in_keys = list(getattr(expert, "in_keys", []))
        self.out_keys = out_keys

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        tensordict = self.expert(tensordict)
        action = tensordict.get(self.action_key)
        noisy = action + self.noise(action.shape).to(action.device, action.dtype)
        tensordict.set(self.action_key, noisy.clamp(self.low, self.high))
        return tensordict

    def extra_repr(self) -> str:
        return f"noise={self.noise!r}, low={self.low}, high={self.high}"
