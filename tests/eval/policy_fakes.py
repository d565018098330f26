"""A tiny untrained policy checkpoint for the evaluation tests."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import torch
from policy.policy_helpers import actor_config

from dlam.modules import FlowActorConfig, FlowMatchingActor
from dlam.training import CheckpointManager, policy_description

#: Tasks whose instructions the tiny policy knows.
TASKS = ("reach", "push")


def tiny_actor_config(**overrides: Any) -> FlowActorConfig:
    """The policy tests' actor (reach and push instructions, 4-dim state, width 32), action-only
    on one 16 px view, horizon 4, 3 Euler steps."""
    base: dict[str, Any] = dict(
        views=("corner2",), latent_views=(), num_latents=0, latent_dim=0, horizon=4, num_steps=3
    )
    return actor_config(**{**base, **overrides})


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
