"""A fake LIBERO task env and faulty factories for the LIBERO evaluation tests (no simulator).

Top-level so that spawned evaluation workers import them by name. The fake writes the keys of
:class:`dlam.envs.LiberoTaskEnv`; it succeeds at its second step when its init state is even,
so every trial's outcome is known in advance.
"""

from __future__ import annotations

import os
import time
from typing import Any

import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.data import Bounded, Categorical, Composite, NonTensor, Unbounded
from torchrl.envs import EnvBase

from dlam.keys import INSTRUCTION_KEY, STATE_KEY, SUCCESS_KEY, image_key

#: Fake suites: three tasks each, one instruction per task.
FAKE_SUITES = {
    suite: [f"{suite} task {t}" for t in range(3)]
    for suite in ("libero_spatial", "libero_object", "libero_goal", "libero_10")
}
#: ``(suite, task_id, init_state_id)`` of the trials :func:`make_faulty_env` breaks.
CRASHING = ("libero_spatial", 1, 1)  # the worker process dies (exit code 3)
HANGING = ("libero_spatial", 2, 0)  # the worker sleeps far past the episode timeout
RAISING = ("libero_object", 0, 1)  # the simulation raises


def fake_suite_tasks(suite: str) -> list[str]:
    """Stands in for :func:`dlam.envs.libero_suite_tasks`."""
    return list(FAKE_SUITES[suite])


class FakeLiberoEnv(EnvBase):
    """LIBERO's keys at any resolution; success at step 2 from an even init state."""

    def __init__(
        self,
        preset: str,
        suite: str,
        task_id: int,
        *,
        cameras: list[str],
        resolution: int,
        max_episode_steps: int,
        init_state_mode: str,
        init_state_id: int,
        faulty: bool = False,
        **overrides: Any,
    ) -> None:
        super().__init__(batch_size=torch.Size([]))
        self.suite, self.task_id, self.cameras = suite, task_id, list(cameras)
        self.resolution, self.max_episode_steps = resolution, max_episode_steps
        self.init_state_id, self.faulty, self.overrides = init_state_id, faulty, overrides
        self.instruction = FAKE_SUITES[suite][task_id]
        self._elapsed = 0
        pixels = Bounded(0, 255, shape=(3, resolution, resolution), dtype=torch.uint8)
        self.observation_spec = Composite(
            observation=Composite(
                image=Composite({c: pixels.clone() for c in self.cameras}, shape=()),
                state=Unbounded(shape=(8,), dtype=torch.float32),
                shape=(),
            ),
            **{
                INSTRUCTION_KEY: NonTensor(shape=(), example_data=self.instruction),
                SUCCESS_KEY: Categorical(2, dtype=torch.bool, shape=(1,)),
            },
            shape=(),
        )
        self.action_spec = Bounded(-1.0, 1.0, shape=(7,), dtype=torch.float32)
        self.reward_spec = Unbounded(shape=(1,), dtype=torch.float32)

    def set_init_state_id(self, index: int) -> None:
        self.init_state_id = int(index)

    def _obs(self, success: bool) -> TensorDict:
        out = TensorDict(
            {
                STATE_KEY: torch.zeros(8),
                INSTRUCTION_KEY: self.instruction,
                SUCCESS_KEY: torch.tensor([success]),
            },
            batch_size=[],
        )
        for camera in self.cameras:
            out.set(
                image_key(camera),
                torch.full((3, self.resolution, self.resolution), 100, dtype=torch.uint8),
            )
        return out

    def _reset(self, tensordict: TensorDictBase | None = None, **kwargs: Any) -> TensorDictBase:
        trial = (self.suite, self.task_id, self.init_state_id)
        if self.faulty and trial == CRASHING:
            os._exit(3)
        if self.faulty and trial == HANGING:
            time.sleep(120)
        self._elapsed = 0
        out = self._obs(False)
        out.update(self.full_done_spec.zero())
        return out

    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        if self.faulty and (self.suite, self.task_id, self.init_state_id) == RAISING:
            raise FloatingPointError("mujoco: simulation unstable (QACC)")
        self._elapsed += 1
        success = self._elapsed >= 2 and self.init_state_id % 2 == 0
        out = self._obs(success)
        truncated = not success and self._elapsed >= self.max_episode_steps
        out["reward"] = torch.tensor([float(success)])
        out["terminated"] = torch.tensor([success])
        out["truncated"] = torch.tensor([truncated])
        out["done"] = torch.tensor([success or truncated])
        return out

    def _set_seed(self, seed: int | None) -> None:
        pass


def make_fake_env(preset: str, suite: str, task_id: int, **kwargs: Any) -> FakeLiberoEnv:
    """An env factory with the signature of :func:`dlam.envs.make_libero_env_from_preset`."""
    return FakeLiberoEnv(preset, suite, task_id, **kwargs)


def make_faulty_env(preset: str, suite: str, task_id: int, **kwargs: Any) -> FakeLiberoEnv:
    """As :func:`make_fake_env`, breaking the trials :data:`CRASHING`, :data:`HANGING` and
    :data:`RAISING`."""
    return FakeLiberoEnv(preset, suite, task_id, faulty=True, **kwargs)
