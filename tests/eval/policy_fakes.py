"""A tiny untrained policy checkpoint for the evaluation tests."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import torch

from dlam.envs import metaworld_instruction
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


def save_tiny_policy(root: Path, *, replan_every: int = 2, seed: int = 0) -> Path:
    """An untrained :func:`tiny_actor_config` actor saved as a policy checkpoint under
    ``root``; returns the checkpoint directory."""
    torch.manual_seed(seed)
    config = tiny_actor_config()
    return CheckpointManager(root / "checkpoints").save(
        1,
        model=FlowMatchingActor(config),
        trainer_state={},
        config=policy_description(config, encoder=None, replan_every=replan_every, config={}),
        variant="policy/action_only",
    )
