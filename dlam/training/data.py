"""Resumable, rank-sharded batch streams: triplets for pretraining, action chunks for policies.

:class:`~dlam.training.Trainer` draws from any :class:`BatchStream`: an endless iterator of
TensorDict batches whose :meth:`~BatchStream.state_dict` continues it exactly after a resume.

Triplets (:class:`TripletStream`): every step's *global* batch is a pure function of
``(seed, step)``: the stream seeds a fresh ``torch.Generator`` from the pair, draws
``global_batch_size`` triplets from the source and hands rank ``r`` of ``W`` the slice
``[r B / W, (r + 1) B / W)``. Hence

- resuming needs no sampler state beyond the step counter (a killed run resumed from step ``s``
  sees exactly the batches the uninterrupted run saw), and
- ``W`` processes at global batch ``B`` train on the same triplets as one process at ``B``.

Each rank draws the global batch's indices and gathers the global batch's frames, then keeps its
shard; at the batch sizes of this project that costs far less than one model step.

Action chunks (:class:`PolicyBatchStream`): a :class:`~dlam.data.PolicyChunkSampler` draws each
global batch from its own generator (its state is the stream state), every rank keeps its shard,
and an optional transform (the frozen encoder's latent targets) labels the shard.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

import torch
from tensordict import TensorDict, TensorDictBase

if TYPE_CHECKING:
    from dlam.data.policy_dataset import PolicyChunkSampler

from dlam.keys import ACTION_IS_PAD_KEY, latent_target_key
from dlam.registry import Registry

__all__ = [
    "DATA_SOURCES",
    "BatchFn",
    "BatchStream",
    "PolicyBatchStream",
    "TripletStream",
    "make_triplet_source",
    "step_generator",
]

#: Draws ``batch_size`` triplets with ``generator``: a TensorDict ``[batch_size]`` holding at least
#: ``pixels`` uint8 ``[B, 3, C, H, W]``.
BatchFn = Callable[[int, torch.Generator], TensorDict]

_MASK64 = (1 << 64) - 1


def _splitmix64(x: int) -> int:
    x = (x + 0x9E3779B97F4A7C15) & _MASK64
    x = ((x ^ (x >> 30)) * 0xBF58476D1CE4E5B9) & _MASK64
    x = ((x ^ (x >> 27)) * 0x94D049BB133111EB) & _MASK64
    return x ^ (x >> 31)


def step_generator(seed: int, step: int) -> torch.Generator:
    """A CPU generator seeded from ``(seed, step)`` through splitmix64 (steps decorrelate)."""
    mixed = _splitmix64(_splitmix64(int(seed) & _MASK64) ^ (int(step) & _MASK64))
    return torch.Generator().manual_seed(mixed & ((1 << 63) - 1))


@runtime_checkable
class BatchStream(Protocol):
    """What :class:`~dlam.training.Trainer` trains on: this rank's batch of every step, resumable.

    Attributes:
        global_batch_size: samples per step over all ranks (the throughput metric counts these).
    """

    global_batch_size: int

    def __next__(self) -> TensorDictBase:
        """This rank's batch of the next step."""
        ...

    def state_dict(self) -> dict[str, Any]:
        """Everything that continues the stream (saved in ``trainer.pt`` under ``data``)."""
        ...

    def load_state_dict(self, state: Mapping[str, Any]) -> None:
        """Continue from a :meth:`state_dict`."""
        ...


def _check_shards(global_batch_size: int, rank: int, world_size: int) -> None:
    if global_batch_size < 1:
        raise ValueError(f"global_batch_size must be positive, got {global_batch_size}")
    if global_batch_size % world_size:
        raise ValueError(
            f"trainer.batch_size={global_batch_size} (the global batch) must be divisible by "
            f"the number of processes {world_size}"
        )
    if not 0 <= rank < world_size:
        raise ValueError(f"rank {rank} outside [0, {world_size})")


class TripletStream:
    """An endless, resumable iterator of this rank's shard of each step's global triplet batch.

    Args:
        batch_fn (BatchFn): draws a global batch from a generator.

    Keyword Args:
        global_batch_size (int): triplets per step over all ranks ``B``.
        seed (int): the stream seed.
        rank (int): this process's rank. Defaults to 0.
        world_size (int): number of processes ``W``; must divide ``B``. Defaults to 1.
        start_step (int): the step of the first batch :func:`next` returns. Defaults to 1
            (steps count optimizer updates from 1).

    Yields:
        TensorDict ``[B / W]``: ``pixels`` uint8 ``[B / W, 3, C, H, W]`` plus the source's other
        keys (``episode``, ``index``, ``gap``, ...).
    """

    def __init__(
        self,
        batch_fn: BatchFn,
        *,
        global_batch_size: int,
        seed: int,
        rank: int = 0,
        world_size: int = 1,
        start_step: int = 1,
    ) -> None:
        _check_shards(global_batch_size, rank, world_size)
        self.batch_fn = batch_fn
        self.global_batch_size = global_batch_size
        self.local_batch_size = global_batch_size // world_size
        self.seed = seed
        self.rank = rank
        self.world_size = world_size
        self.step = start_step

    def batch(self, step: int) -> TensorDict:
        """This rank's shard of the global batch of ``step`` (does not move the stream)."""
        batch = self.batch_fn(self.global_batch_size, step_generator(self.seed, step))
        if batch.batch_size != torch.Size([self.global_batch_size]):
            raise ValueError(
                f"the batch source returned batch size {list(batch.batch_size)}; expected "
                f"[{self.global_batch_size}]"
            )
        start = self.rank * self.local_batch_size
        return batch[start : start + self.local_batch_size]

    def __iter__(self) -> Iterator[TensorDict]:
        return self

    def __next__(self) -> TensorDict:
        batch = self.batch(self.step)
        self.step += 1
        return batch

    def state_dict(self) -> dict[str, int]:
        """``{"seed", "step"}``: all it takes to continue the stream."""
        return {"seed": self.seed, "step": self.step}

    def load_state_dict(self, state: Mapping[str, int]) -> None:
        """Continue from a :meth:`state_dict`; a different seed is refused."""
        if int(state["seed"]) != self.seed:
            raise ValueError(
                f"the saved data stream has seed {state['seed']}, this one {self.seed}"
            )
        self.step = int(state["step"])


class PolicyBatchStream:
    """An endless, resumable iterator of this rank's shard of policy-training batches.

    Every rank draws the same global batch (the samplers share a seed, so their generators stay in
    step) and keeps its slice; in one process the stream yields exactly
    ``sampler.sample(global_batch_size)`` (then the transform).

    Args:
        sampler (PolicyChunkSampler): draws the global batches; its generator is the stream state.

    Keyword Args:
        global_batch_size (int): samples per step over all ranks ``B``.
        rank (int): this process's rank. Defaults to 0.
        world_size (int): number of processes ``W``; must divide ``B``. Defaults to 1.
        transform (callable, optional): applied to this rank's shard (e.g. a
            :class:`~dlam.envs.LatentTargetTransform` writing ``("latent_target", view)``).
        device (torch.device, optional): where the shard goes before the transform (the
            transform's encoder must live there). ``None``: stay on the CPU.

    Yields:
        TensorDict ``[B / W]``: the keys of :class:`~dlam.data.PolicyChunkSampler` (action chunk,
        pad mask, images, state, instruction, ...) plus what the transform writes.
    """

    def __init__(
        self,
        sampler: PolicyChunkSampler,
        *,
        global_batch_size: int,
        rank: int = 0,
        world_size: int = 1,
        transform: Callable[[TensorDictBase], TensorDictBase] | None = None,
        device: torch.device | str | None = None,
    ) -> None:
        _check_shards(global_batch_size, rank, world_size)
        self.sampler = sampler
        self.global_batch_size = global_batch_size
        self.local_batch_size = global_batch_size // world_size
        self.rank = rank
        self.world_size = world_size
        self.transform = transform
        self.device = device

    def __iter__(self) -> Iterator[TensorDictBase]:
        return self

    def __next__(self) -> TensorDictBase:
        batch = self.sampler.sample(self.global_batch_size)
        if self.world_size > 1:
            start = self.rank * self.local_batch_size
            batch = batch[start : start + self.local_batch_size]
        if self.device is not None:
            batch = batch.to(self.device)
        return batch if self.transform is None else self.transform(batch)

    def state_dict(self) -> dict[str, Any]:
        """The sampler's state (``{"generator"}``)."""
        return self.sampler.state_dict()

    @torch.no_grad()
    def transformed_latents(
        self, views: tuple[str, ...] | list[str], *, num_samples: int = 256, seed: int = 0
    ) -> dict[str, torch.Tensor]:
        """The transform's latent targets of a fixed, seeded set of start rows (the stream's
        own generator is not touched), valid chunk steps only.

        Args:
            views: the views whose ``("latent_target", view)`` the transform writes.

        Keyword Args:
            num_samples: start rows drawn (without replacement; all when fewer exist).
            seed: seed of the draw.

        Returns:
            ``{view: float32 [M, K, d]}`` on the CPU: every valid step of the drawn chunks.

        Raises:
            ValueError: the stream has no transform.
        """
        if self.transform is None:
            raise ValueError("the stream has no transform writing latent targets")
        generator = torch.Generator().manual_seed(seed)
        rows = torch.randperm(len(self.sampler), generator=generator)[:num_samples]
        parts: dict[str, list[torch.Tensor]] = {v: [] for v in views}
        for start in range(0, rows.numel(), self.local_batch_size):
            batch = self.sampler.get(rows[start : start + self.local_batch_size])
            if self.device is not None:
                batch = batch.to(self.device)
            batch = self.transform(batch)
            valid = ~batch.get(ACTION_IS_PAD_KEY)
            for view in views:
                parts[view].append(batch.get(latent_target_key(view))[valid].float().cpu())
        return {view: torch.cat(p) for view, p in parts.items()}

    def load_state_dict(self, state: Mapping[str, Any]) -> None:
        """Continue from a :meth:`state_dict`."""
        self.sampler.load_state_dict(state)


def _synthetic_batch_fn(
    cfg: Mapping[str, Any], image_size: int, sampler: Mapping[str, Any]
) -> BatchFn:
    from dlam.data.synthetic import make_video, sample_sprite_triplets

    del sampler  # the synthetic source carries its own gap
    video = make_video(
        cfg.get("video", "sprites"),
        int(cfg["num_episodes"]),
        int(cfg["episode_length"]),
        image_size=image_size,
        max_speed=float(cfg.get("max_speed", 2.0)),
        seed=int(cfg.get("seed", 0)),
        sprite_size=int(cfg.get("sprite_size") or max(2, image_size // 5)),
        num_distractors=int(cfg.get("num_distractors", 0)),
        textured_background=bool(cfg.get("textured_background", True)),
        noise_levels=cfg.get("noise_levels"),
    )
    gap = int(cfg["gap"])

    def batch_fn(batch_size: int, generator: torch.Generator) -> TensorDict:
        return sample_sprite_triplets(video, batch_size, gap, generator=generator)

    return batch_fn


def _dataset_batch_fn(
    cfg: Mapping[str, Any], image_size: int, sampler: Mapping[str, Any]
) -> BatchFn:
    from dlam.data.dataset import load_dataset
    from dlam.data.samplers import TripletSampler

    path = cfg.get("path")
    if path is None:
        raise ValueError(
            f"data source {cfg.get('source')!r} reads an on-disk episode dataset: set data.path "
            "to a directory written by dlam-collect (or the video-folder / LeRobot import)"
        )
    dataset = load_dataset(path)
    if tuple(dataset.resolution) != (image_size, image_size):
        raise ValueError(
            f"{path} holds {tuple(dataset.resolution)} frames but model_size.image_size is "
            f"{image_size}; collect at that resolution or set model_size.image_size"
        )
    gaps = sampler.get("gaps", 10)
    triplets = TripletSampler(
        dataset,
        batch_size=1,
        gaps=gaps if isinstance(gaps, int) else [int(g) for g in gaps],
        cameras=sampler.get("cameras"),
        split=sampler.get("split", "train"),
    )

    def batch_fn(batch_size: int, generator: torch.Generator) -> TensorDict:
        triplets.generator = generator
        return triplets.sample(batch_size)

    return batch_fn


_SourceFactory = Callable[[Mapping[str, Any], int, Mapping[str, Any]], BatchFn]

#: ``data.source`` → the factory of its :data:`BatchFn` ``(data_cfg, image_size, sampler_cfg)``.
#: Every other source name (``metaworld``, ``video_folder``, ``lerobot``) is an on-disk dataset.
DATA_SOURCES: Registry[_SourceFactory] = Registry(
    "data.source",
    {"synthetic": _synthetic_batch_fn, "dataset": _dataset_batch_fn},
    plural="sources",
)


def make_triplet_source(
    cfg: Mapping[str, Any],
    *,
    sampler: Mapping[str, Any] | None = None,
    image_size: int,
    batch_size: int,
    seed: int,
    rank: int = 0,
    world_size: int = 1,
) -> TripletStream:
    """The triplet stream of a ``data`` config group.

    Args:
        cfg: the ``data`` group. ``source`` picks the kind: ``"synthetic"`` (procedural video;
            keys ``video`` (``"sprites"``, ``"translation"``, a panning texture, or
            ``"jittered_translation"`` / ``"pixel_noise_translation"``, the panning texture with
            a known per-episode uncertainty level from ``noise_levels``),
            ``num_episodes``, ``episode_length``, ``gap``, ``max_speed``, ``seed``, and for
            sprites ``sprite_size``, ``num_distractors``, ``textured_background``) or any other
            name for an on-disk episode dataset at ``path`` (``metaworld``, ``video_folder``,
            ``lerobot``, ``dataset``). Other keys (collection settings) are ignored.

    Keyword Args:
        sampler: the ``sampler`` settings of on-disk sources: ``gaps`` (int or list, default
            10), ``cameras`` (``None``: all), ``split`` (default ``"train"``).
        image_size: the model's frame side (on-disk frames must match it).
        batch_size: the global batch size.
        seed: the stream seed (the trainer seed).
        rank: this process's rank.
        world_size: number of processes.

    Returns:
        A :class:`TripletStream` starting at step 1.
    """
    source = cfg.get("source")
    if source is None:
        raise ValueError(
            f"the data config has no 'source' key; expected one of {sorted(DATA_SOURCES)} or the "
            "name of an on-disk dataset source with a 'path'"
        )
    factory = DATA_SOURCES.get(source, _dataset_batch_fn)
    return TripletStream(
        factory(cfg, image_size, sampler or {}),
        global_batch_size=batch_size,
        seed=seed,
        rank=rank,
        world_size=world_size,
    )
