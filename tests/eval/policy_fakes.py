"""A tiny untrained policy checkpoint and a still LIBERO stand-in for the evaluation tests."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.data import Bounded, Categorical, Composite, NonTensor, Unbounded
from torchrl.envs import EnvBase

from dlam.envs import metaworld_instruction
from dlam.keys import INSTRUCTION_KEY, STATE_KEY, SUCCESS_KEY, image_key
from dlam.modules import FlowActorConfig, FlowMatchingActor
from dlam.training import CheckpointManager, policy_description

#: Tasks whose instructions the tiny policy knows.
TASKS = ("reach", "push")


def tiny_actor_config(**overrides: Any) -> FlowActorConfig:
    """An action-only actor on one 16 px MetaWorld view and the 4-dim state, horizon 4."""
    base: dict[str, Any] = dict(
        action_dim=4,
        horizon=4,
        views=("corner2",),
        image_size=16,
        instructions=tuple(map(metaworld_instruction, TASKS)),
        state_dim=4,
        width=32,
        depth=1,
        num_heads=2,
        num_steps=3,
    )
    base.update(overrides)
    return FlowActorConfig(**base)


def save_tiny_policy(
    root: Path, *, replan_every: int = 2, seed: int = 0, **config_overrides: Any
) -> Path:
    """An untrained :func:`tiny_actor_config` actor saved as a policy checkpoint under
    ``root``; returns the checkpoint directory."""
    torch.manual_seed(seed)
    config = tiny_actor_config(**config_overrides)
    return CheckpointManager(root / "checkpoints").save(
        1,
        model=FlowMatchingActor(config),
        trainer_state={},
        config=policy_description(config, encoder=None, replan_every=replan_every, config={}),
        variant="policy/action_only",
    )


#: The LIBERO stand-in's suite, its instructions, camera, action and state sizes.
LIBERO_SUITE = "libero_spatial"
LIBERO_INSTRUCTIONS = ("put the bowl on the plate", "open the drawer")
LIBERO_VIEW, LIBERO_ACTION_DIM, LIBERO_STATE_DIM = "agentview", 7, 8


class StillLiberoEnv(EnvBase):
    """The keys of a LIBERO task env with a constant observation per task, never successful:
    whatever differs between two of its trials comes from the policy's noise."""

    def __init__(
        self,
        preset: str,
        suite: str,
        task_id: int,
        *,
        cameras: list[str],
        resolution: int,
        max_episode_steps: int,
        **settings: Any,
    ) -> None:
        super().__init__(batch_size=torch.Size([]))
        self.task_id, self.cameras, self.resolution = task_id, list(cameras), resolution
        self.max_episode_steps, self.elapsed = max_episode_steps, 0
        self.instruction = LIBERO_INSTRUCTIONS[task_id]
        pixels = Bounded(0, 255, shape=(3, resolution, resolution), dtype=torch.uint8)
        self.observation_spec = Composite(
            observation=Composite(
                image=Composite({c: pixels.clone() for c in self.cameras}, shape=()),
                state=Unbounded(shape=(LIBERO_STATE_DIM,), dtype=torch.float32),
                shape=(),
            ),
            **{
                INSTRUCTION_KEY: NonTensor(shape=(), example_data=self.instruction),
                SUCCESS_KEY: Categorical(2, dtype=torch.bool, shape=(1,)),
            },
            shape=(),
        )
        self.action_spec = Bounded(-1.0, 1.0, shape=(LIBERO_ACTION_DIM,), dtype=torch.float32)
        self.reward_spec = Unbounded(shape=(1,), dtype=torch.float32)

    def set_init_state_id(self, index: int) -> None:
        pass

    def _obs(self) -> TensorDict:
        out = TensorDict(
            {
                STATE_KEY: torch.full((LIBERO_STATE_DIM,), 0.1 * self.task_id),
                INSTRUCTION_KEY: self.instruction,
                SUCCESS_KEY: torch.tensor([False]),
            },
            batch_size=[],
        )
        for camera in self.cameras:
            level = 60 + 40 * self.task_id
            frame = torch.full((3, self.resolution, self.resolution), level, dtype=torch.uint8)
            out.set(image_key(camera), frame)
        return out

    def _reset(self, tensordict: TensorDictBase | None = None, **kwargs: Any) -> TensorDict:
        self.elapsed = 0
        out = self._obs()
        out.update(self.full_done_spec.zero())
        return out

    def _step(self, tensordict: TensorDictBase) -> TensorDict:
        self.elapsed += 1
        out = self._obs()
        truncated = self.elapsed >= self.max_episode_steps
        out["reward"] = torch.zeros(1)
        out["terminated"] = torch.tensor([False])
        out["truncated"] = torch.tensor([truncated])
        out["done"] = torch.tensor([truncated])
        return out

    def _set_seed(self, seed: int | None) -> None:
        pass


def make_still_libero_env(preset: str, suite: str, task_id: int, **kwargs: Any) -> StillLiberoEnv:
    """An env factory with the signature of :func:`dlam.envs.make_libero_env_from_preset`."""
    return StillLiberoEnv(preset, suite, task_id, **kwargs)
