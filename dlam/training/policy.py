"""Loading a trained flow-matching policy from its checkpoint, for evaluation and deployment."""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from dlam.modules.flow_actor import FlowActorConfig, FlowMatchingActor
from dlam.training.checkpoint import CheckpointError, load_weights, read_checkpoint_config

__all__ = ["POLICY_KIND", "LoadedPolicy", "load_policy"]

#: ``config.json["kind"]`` of a policy checkpoint.
POLICY_KIND = "dlam-policy"


@dataclass
class LoadedPolicy:
    """A policy checkpoint, rebuilt.

    Attributes:
        actor: the :class:`~dlam.modules.FlowMatchingActor`, in eval mode.
        config: the actor config.
        encoder: ``{"path", "variant", "step"}`` of the encoder whose latents it was trained on
            (``None`` for an action-only policy).
        replan_every: executed actions between re-plans (from the training config).
        step: optimizer updates.
        path: the checkpoint directory.
        render: the render description of its training data (``metadata["render"]``,
            :mod:`dlam.data.format`); ``None`` for checkpoints of data without one (older
            datasets, imports, older checkpoints).
    """

    actor: FlowMatchingActor
    config: FlowActorConfig
    encoder: dict[str, Any] | None
    replan_every: int
    step: int
    path: Path
    render: dict[str, Any] | None = None


def load_policy(path: str | os.PathLike, *, device: str = "cpu") -> LoadedPolicy:
    """Rebuild the actor of a policy checkpoint (a run dir, ``checkpoints`` dir or step dir).

    Raises:
        CheckpointError: missing/corrupt, or a pretraining (not a policy) checkpoint.
    """
    directory, description = read_checkpoint_config(path)
    if description.get("kind") != POLICY_KIND:
        raise CheckpointError(
            f"{directory} is not a policy checkpoint (config.json kind "
            f"{description.get('kind')!r}, expected {POLICY_KIND!r}); pretraining checkpoints "
            "load with dlam.training.load_pretrained"
        )
    config = FlowActorConfig.from_dict(description["actor_config"])
    actor = FlowMatchingActor(config)
    step = load_weights(actor, directory, device=device)
    return LoadedPolicy(
        actor=actor.to(device).eval(),
        config=config,
        encoder=description.get("encoder"),
        replan_every=int(description.get("replan_every", config.horizon)),
        step=step,
        path=directory,
        render=description.get("render"),
    )
