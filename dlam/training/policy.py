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
        normalization: the ``normalization`` description of its ``config.json``
            (:func:`~dlam.training.fit_normalizer`; the values are buffers of the actor);
            ``None`` for checkpoints without one.
        run_config: the resolved training run config (``None`` when not recorded).
        data: ``{"path", "sha256"}`` of its training dataset (the digest of what the dataset
            holds, :meth:`~dlam.data.EpisodeDataset.content_digest`); ``None`` for older
            checkpoints.
    """

    actor: FlowMatchingActor
    config: FlowActorConfig
    encoder: dict[str, Any] | None
    replan_every: int
    step: int
    path: Path
    render: dict[str, Any] | None = None
    normalization: dict[str, Any] | None = None
    run_config: dict[str, Any] | None = None
    data: dict[str, Any] | None = None

    @classmethod
    def from_description(
        cls,
        actor: FlowMatchingActor,
        description: dict[str, Any],
        *,
        step: int,
        path: Path,
        device: str = "cpu",
    ) -> LoadedPolicy:
        """The loaded policy of ``actor`` (its weights in place) and the ``config.json`` that
        describes it (a checkpoint's or a pretrained folder's: ``actor_config``, ``encoder``,
        ``replan_every``, ``render``, ``normalization``, ``config``)."""
        config = actor.config
        normalization = dict(description.get("normalization") or {})
        normalization.pop("tensors", None)  # a pretrained folder's names of the buffers
        return cls(
            actor=actor.to(device).eval(),
            config=config,
            encoder=description.get("encoder"),
            replan_every=int(description.get("replan_every", config.horizon)),
            step=step,
            path=path,
            render=description.get("render"),
            normalization=normalization or None,
            run_config=description.get("config"),
            data=description.get("data"),
        )

    def save_pretrained(self, directory: str | os.PathLike, *, overwrite: bool = False) -> Path:
        """Write a self-describing folder; see :func:`dlam.training.save_pretrained`."""
        from dlam.training.pretrained_folder import save_pretrained

        return save_pretrained(self, directory, overwrite=overwrite)

    @classmethod
    def from_pretrained(cls, directory: str | os.PathLike, *, device: str = "cpu") -> LoadedPolicy:
        """Load a folder written by :meth:`save_pretrained` (safetensors and JSON only).

        Raises:
            PretrainedFolderError: not a dlam pretrained folder, or one holding an encoder.
        """
        from dlam.training.pretrained_folder import POLICY_FOLDER_KIND, from_pretrained

        return from_pretrained(directory, kind=POLICY_FOLDER_KIND, device=device)


def load_policy(path: str | os.PathLike, *, device: str = "cpu") -> LoadedPolicy:
    """Rebuild the actor of a policy checkpoint (a run dir, ``checkpoints`` dir or step dir), or
    of a pretrained folder (:func:`~dlam.training.save_pretrained`).

    Raises:
        CheckpointError: missing/corrupt, or a pretraining (not a policy) checkpoint.
    """
    from dlam.training.pretrained_folder import is_pretrained_folder

    if is_pretrained_folder(path):
        return LoadedPolicy.from_pretrained(path, device=device)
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
    return LoadedPolicy.from_description(
        actor, description, step=step, path=directory, device=device
    )
