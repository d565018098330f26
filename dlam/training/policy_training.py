"""Factories of policy training: the latent-target source, the batch stream, the actor config,
the normalisation statistics, the checkpoint's ``config.json`` and the config entries a resumed
policy run must share.

The ``train_policy`` recipe wires these with :class:`~dlam.training.Trainer`;
:func:`~dlam.training.load_policy` reads what they describe.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import torch

from dlam.data import EpisodeDataset
from dlam.data.policy_dataset import LatentLabels, PolicyChunkSampler, default_labels_path
from dlam.modules.flow_actor import FlowActorConfig, FlowMatchingActor
from dlam.modules.normalization import (
    ABSOLUTE_STD_FLOOR,
    RELATIVE_STD_FLOOR,
    compute_feature_stats,
    latent_feature,
)
from dlam.training.data import PolicyBatchStream
from dlam.training.policy import POLICY_KIND
from dlam.training.pretrained import load_pretrained
from dlam.training.trainer import TRAINER_RESUME_MUST_MATCH

if TYPE_CHECKING:
    from dlam.envs.latent_target import LatentTargetTransform

__all__ = [
    "LATENT_SOURCES",
    "POLICY_RESUME_MUST_MATCH",
    "LatentSource",
    "fit_normalizer",
    "make_actor_config",
    "make_latent_source",
    "make_policy_stream",
    "policy_description",
    "policy_variant",
]

#: Values of ``latent_source``: precomputed ``labels`` or the frozen ``encoder`` on every batch.
LATENT_SOURCES = ("labels", "encoder")

#: Config entries a resumed policy run must share with the checkpoint (dotted paths).
POLICY_RESUME_MUST_MATCH = (
    "policy",
    "optim",
    "data_path",
    "views",
    "split",
    "latent_source",
    "labels_path",
    "encoder_checkpoint",
    *TRAINER_RESUME_MUST_MATCH,
)


@dataclass
class LatentSource:
    """Where a joint policy's latent targets come from.

    Attributes:
        labels: precomputed labels (``latent_source=labels``), else ``None``.
        transform: the frozen encoder writing ``("latent_target", view)`` on frame windows
            (``latent_source=encoder``), else ``None``.
        encoder: ``{"path", "variant", "step", "sha256", "label_gap", "informativeness"}`` of
            the encoder (recorded in the checkpoint): ``sha256`` the digest of its weights
            (absent from labels written before it was recorded), ``label_gap`` the frames from
            source to target of the latent targets (1 for the on-the-fly transform),
            ``informativeness`` the labels' per-view PSNR gaps (true z − z = 0, true z −
            another pair's z; dB), or ``None``.
        latent_shape: ``(K, d)`` of one latent target.
    """

    labels: LatentLabels | None
    transform: LatentTargetTransform | None
    encoder: dict[str, Any]
    latent_shape: tuple[int, int]


def make_latent_source(
    config: Mapping[str, Any], dataset: EpisodeDataset, views: Sequence[str]
) -> LatentSource:
    """The latent source a ``train_policy`` config asks for.

    Args:
        config: the resolved ``train_policy`` config: ``latent_source`` (one of
            :data:`LATENT_SOURCES`), ``labels_path`` (``None``: next to the dataset),
            ``encoder_checkpoint`` and ``policy.horizon``.
        dataset: the policy dataset (its path locates default labels).
        views: the views to label.

    Raises:
        ValueError: an unknown ``latent_source``, or ``encoder`` without ``encoder_checkpoint``.
    """
    source = config["latent_source"]
    if source not in LATENT_SOURCES:
        raise ValueError(f"latent_source={source!r}; expected one of {LATENT_SOURCES}")
    if source == "labels":
        path = config["labels_path"] or default_labels_path(dataset.path)
        labels = LatentLabels.load(path)
        encoder = {
            **labels.meta["encoder"],
            "label_gap": labels.gap,
            "informativeness": _informativeness_record(labels.meta.get("informativeness")),
        }
        return LatentSource(labels, None, encoder, labels.latent_shape)
    if not config["encoder_checkpoint"]:
        raise ValueError("latent_source=encoder needs encoder_checkpoint=<pretraining checkpoint>")
    from dlam.envs.latent_target import LatentTargetTransform  # dlam.envs is heavy: on demand

    pretrained = load_pretrained(config["encoder_checkpoint"])
    transform = LatentTargetTransform(pretrained.encoder, views, config["policy"]["horizon"])
    encoder = {
        "path": str(pretrained.path),
        "variant": pretrained.variant,
        "step": pretrained.step,
        "sha256": pretrained.weights_digest,
        "label_gap": 1,
        "informativeness": None,
    }
    shape = (pretrained.model_config.num_latents, pretrained.model_config.latent_dim)
    return LatentSource(None, transform, encoder, shape)


def _informativeness_record(info: Mapping[str, Any] | None) -> dict[str, Any] | None:
    """The per-view gaps of ``labels.json["informativeness"]`` (``None`` when not measured)."""
    if not info or info.get("status") != "ok":
        return None
    keys = ("num_pairs", "gap_zero_db", "gap_shuffled_db", "psnr_true_z", "collapsed")
    return {view: {k: v[k] for k in keys} for view, v in info["views"].items()}


def make_policy_stream(
    config: Mapping[str, Any],
    dataset: EpisodeDataset,
    views: Sequence[str],
    latents: LatentSource | None,
    *,
    batch_size: int,
    seed: int,
    rank: int = 0,
    world_size: int = 1,
    device: torch.device | str | None = None,
) -> PolicyBatchStream:
    """The policy batches of a ``train_policy`` config.

    A :class:`~dlam.data.PolicyChunkSampler` over ``split`` of the dataset with the
    ``policy.horizon`` chunks (and the state when ``policy.use_state``), reading the latent
    labels of ``views`` or frame windows for the encoder transform as ``latents`` says.

    Args:
        config: the resolved ``train_policy`` config (``split``, ``policy``).
        dataset: the policy dataset.
        views: the cameras read.
        latents: the latent source of a joint policy (``None``: action-only).

    Keyword Args:
        batch_size: the global batch size.
        seed: the sampler seed (the trainer seed).
        rank: this process's rank.
        world_size: number of processes.
        device: where the batches go (the encoder transform is moved there too).
    """
    labels = latents.labels if latents is not None else None
    transform = latents.transform if latents is not None else None
    sampler = PolicyChunkSampler(
        dataset,
        horizon=config["policy"]["horizon"],
        views=views,
        split=config["split"],
        labels=labels,
        latent_views=views if labels is not None else (),
        frame_windows=transform is not None,
        use_state=config["policy"]["use_state"],
        seed=seed,
    )
    return PolicyBatchStream(
        sampler,
        global_batch_size=batch_size,
        rank=rank,
        world_size=world_size,
        transform=transform if transform is None or device is None else transform.to(device),
        device=device,
    )


def make_actor_config(
    policy: Mapping[str, Any],
    sampler: PolicyChunkSampler,
    latent_shape: tuple[int, int] | None,
    image_size: int,
) -> FlowActorConfig:
    """The actor config of a ``policy`` group on the sampler's data.

    Args:
        policy: the ``policy`` config group (network sizes, horizon, attention, ...).
        sampler: gives the action and state sizes, the views and the instructions.
        latent_shape: ``(K, d)`` of a joint policy; ``None`` for an action-only policy.
        image_size: the dataset's frame side.
    """
    joint = latent_shape is not None
    return FlowActorConfig(
        action_dim=sampler.action_dim,
        horizon=policy["horizon"],
        views=sampler.views,
        image_size=image_size,
        instructions=sampler.instructions,
        latent_views=sampler.views if joint else (),
        num_latents=latent_shape[0] if joint else 0,
        latent_dim=latent_shape[1] if joint else 0,
        state_dim=sampler.state_dim if policy["use_state"] else None,
        width=policy["width"],
        depth=policy["depth"],
        num_heads=policy["num_heads"],
        mlp_ratio=policy["mlp_ratio"],
        image_encoder=policy["image_encoder"],
        patch_size=policy["patch_size"],
        latent_tokens=policy["latent_tokens"],
        attention=policy["attention"],
        num_steps=policy["num_steps"],
        action_clip=policy["action_clip"],
        normalization=policy["normalization"],
    )


def fit_normalizer(
    actor: FlowMatchingActor,
    stream: PolicyBatchStream,
    latents: LatentSource | None,
    *,
    latent_samples: int = 256,
) -> dict[str, Any]:
    """Fill the actor's normalizer with the statistics of the training data.

    Actions and state: over the sampler's split (:meth:`~dlam.data.PolicyChunkSampler.
    normalization_stats`). Latent targets: the labels' (written at label time), or, with the
    on-the-fly encoder, the transform's targets on ``latent_samples`` seeded start rows.

    Returns:
        The ``normalization`` entry of the checkpoint's ``config.json``: ``mode``,
        ``std_floor`` (``absolute``, ``relative``) and per feature ``shape``, ``count`` and
        ``source`` (the values themselves are buffers in the weights file). ``{"mode": "none"}``
        when the actor does not normalise.
    """
    if not actor.normalizer.enabled:
        return {"mode": actor.normalizer.mode}
    sampler = stream.sampler
    stats = sampler.normalization_stats()
    sources = {name: f"split {sampler.split!r} of {sampler.dataset.path}" for name in stats}
    for view in sampler.latent_views:
        sources[latent_feature(view)] = f"labels {sampler.labels.path}"
    if latents is not None and latents.transform is not None:
        targets = stream.transformed_latents(actor.latent_views, num_samples=latent_samples)
        for view, z in targets.items():
            stats[latent_feature(view)] = compute_feature_stats(z)
            sources[latent_feature(view)] = "the frozen encoder on seeded training chunks"
    actor.normalizer.set_stats(stats)
    return {
        **actor.normalizer.describe(),
        "std_floor": {"absolute": ABSOLUTE_STD_FLOOR, "relative": RELATIVE_STD_FLOOR},
        "features": {
            name: {"shape": list(shape), "count": stats[name].count, "source": sources[name]}
            for name, shape in actor.normalizer.shapes.items()
        },
    }


def policy_description(
    actor_config: FlowActorConfig,
    *,
    encoder: Mapping[str, Any] | None,
    replan_every: int,
    config: Mapping[str, Any],
    normalization: Mapping[str, Any] | None = None,
    render: Mapping[str, Any] | None = None,
    data: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """The ``config.json`` of a policy checkpoint (the trainer adds ``step`` and ``precision``).

    Keys: ``kind`` (:data:`~dlam.training.POLICY_KIND`), ``actor_config`` (the
    :class:`FlowActorConfig` fields), ``encoder`` (:attr:`LatentSource.encoder` or ``None``),
    ``replan_every`` (int), ``config`` (the resolved run config), ``render`` (the training
    dataset's ``metadata["render"]``, :mod:`dlam.data.format`; ``None`` when it has none),
    ``data`` (``{"path", "sha256"}`` of the training dataset:
    :meth:`~dlam.data.EpisodeDataset.content_digest`; ``None`` when not given) and, when given,
    ``normalization`` (:func:`fit_normalizer`).
    """
    return {
        "kind": POLICY_KIND,
        "actor_config": actor_config.to_dict(),
        "encoder": None if encoder is None else dict(encoder),
        "replan_every": replan_every,
        "config": dict(config),
        "render": None if render is None else dict(render),
        "data": None if data is None else dict(data),
        **({} if normalization is None else {"normalization": dict(normalization)}),
    }


def policy_variant(name: str, encoder: Mapping[str, Any] | None) -> str:
    """``policy/<name>`` or ``policy/<name>/<encoder variant>``: a policy checkpoint's variant."""
    return f"policy/{name}" + (f"/{encoder['variant']}" if encoder else "")
