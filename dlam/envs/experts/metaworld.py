"""MetaWorld's scripted experts (``metaworld.policies``) as a TensorDict policy."""

from __future__ import annotations

import warnings

import numpy as np
import torch
from metaworld.policies import ENV_POLICY_MAP
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase
from tensordict.utils import NestedKey

from dlam.envs.experts.noise import HeldGaussianNoise
from dlam.envs.metaworld import FULL_STATE_KEY
from dlam.envs.metaworld_tasks import TASK_SUFFIX, canonical_task
from dlam.keys import ACTION_KEY

__all__ = ["MetaWorldExpertPolicy"]


class MetaWorldExpertPolicy(TensorDictModuleBase):
    """The scripted MetaWorld expert of one task, reading and writing tensordicts.

    Usable as ``env.rollout(policy=...)`` and in TorchRL collectors. The expert is
    deterministic; optional Gaussian noise (:class:`~dlam.envs.experts.noise.HeldGaussianNoise`:
    own seeded generator, so runs repeat; each draw can be held for several steps) is added
    before the action is clipped to ``[-1, 1]``.

    Keys (any batch shape ``*B``)::

        in:  ("observation", "full_state")   float [*B, 39]
        out: action                          float32 [*B, 4]

    Args:
        task: an MT50 task name, with or without ``-v3``.

    Keyword Args:
        noise_std: standard deviation of the Gaussian action noise. Defaults to ``0.0``.
        noise_hold_steps: how many consecutive calls reuse one noise draw (1: white noise;
            the draw is also renewed when the batch shape changes). Defaults to ``1``.
        seed: seed of the noise generator. Defaults to ``0``.
        in_key: observation key. Defaults to ``("observation", "full_state")``.
        out_key: action key. Defaults to :data:`dlam.keys.ACTION_KEY`.

    Raises:
        ValueError: on an unknown task (the message lists the valid ones) or a negative
            ``noise_std`` or a ``noise_hold_steps`` below 1.

    Examples:
        >>> env = make_metaworld_env("reach", render=False)
        >>> policy = MetaWorldExpertPolicy("reach")
        >>> env.rollout(200, policy)["next", "success"].any()
        tensor(True)
    """

    def __init__(
        self,
        task: str,
        *,
        noise_std: float = 0.0,
        noise_hold_steps: int = 1,
        seed: int = 0,
        in_key: NestedKey = FULL_STATE_KEY,
        out_key: NestedKey = ACTION_KEY,
    ) -> None:
        super().__init__()
        self.task = canonical_task(task)
        self._noise = HeldGaussianNoise(noise_std, hold_steps=noise_hold_steps, seed=seed)
        self.noise_std = float(noise_std)
        self.noise_hold_steps = self._noise.hold_steps
        self.seed = self._noise.seed
        self.in_keys = [in_key]
        self.out_keys = [out_key]
        self._expert = ENV_POLICY_MAP[self.task + TASK_SUFFIX]()

    def reset_noise(self, seed: int | None = None) -> None:
        """Restarts the noise generator (from ``seed``, else from the constructor's seed)."""
        self._noise.reset(seed)

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        obs = tensordict.get(self.in_keys[0])
        flat = obs.detach().reshape(-1, obs.shape[-1]).to("cpu", torch.float64).numpy()
        with warnings.catch_warnings():
            # the experts' gains deliberately exceed the action range ("Constant(s) may be
            # too high"); the actions are clipped below
            warnings.simplefilter("ignore", UserWarning)
            actions = np.stack([self._expert.get_action(row) for row in flat])
        action = torch.as_tensor(actions, dtype=torch.float32).reshape(*obs.shape[:-1], -1)
        if self._noise.active:
            action = action + self._noise(action.shape)
        tensordict.set(self.out_keys[0], action.clamp_(-1.0, 1.0).to(obs.device))
        return tensordict

    def extra_repr(self) -> str:
        return (
            f"task={self.task!r}, noise_std={self.noise_std}, "
            f"noise_hold_steps={self.noise_hold_steps}, seed={self.seed}"
        )
