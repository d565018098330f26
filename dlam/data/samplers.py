"""Equal-gap triplet sampling for pretraining and evaluation windows from held-out episodes.

Both draw a start frame uniformly over every valid position of the eligible episodes (an
episode of length ``L`` offers ``L - span`` starts for a window spanning ``span`` frame steps),
so windows never cross an episode boundary. Frames are gathered straight from the memory-mapped
storage in one indexing call per camera.
"""

from __future__ import annotations

import logging
import os
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.data import ReplayBuffer
from torchrl.data.replay_buffers.samplers import Sampler
from torchrl.envs import Transform

from dlam.data.dataset import EpisodeDataset, load_dataset
from dlam.keys import EPISODE_KEY, GAP_KEY, INDEX_KEY, PIXELS_KEY, VIEW_KEY, image_key

__all__ = [
    "VIEW_KEY",
    "EqualGapSampler",
    "TripletFrames",
    "TripletSampler",
    "make_triplet_buffer",
    "benchmark_sampling",
    "sample_eval_windows",
]

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class _Starts:
    """Every valid start of a window spanning ``span`` frame steps, over the eligible episodes.

    Attributes:
        episodes: eligible episode ids ``[E']``.
        first: global frame offset of each eligible episode ``[E']``.
        offsets: cumulative number of valid starts before each eligible episode ``[E']``.
        total: number of valid starts.
    """

    episodes: torch.Tensor
    first: torch.Tensor
    offsets: torch.Tensor
    total: int

    @classmethod
    def build(
        cls, dataset: EpisodeDataset, episodes: torch.Tensor, span: int, what: str
    ) -> _Starts:
        lengths = dataset.lengths[episodes]
        keep = lengths > span
        skipped = int((~keep).sum())
        if skipped:
            logger.info(
                "%s: skipping %d of %d episodes shorter than %d frames.",
                what,
                skipped,
                len(episodes),
                span + 1,
            )
        if not keep.any():
            raise ValueError(
                f"{what}: no episode of {dataset.path} is long enough: {span + 1} frames needed, "
                f"the longest of the {len(episodes)} candidates has "
                f"{int(lengths.max()) if len(lengths) else 0}."
            )
        episodes = episodes[keep]
        counts = lengths[keep] - span
        offsets = torch.cumsum(counts, 0) - counts
        return cls(episodes, dataset.starts[episodes], offsets, int(counts.sum()))

    def locate(self, flat: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """Maps flat start numbers ``[B]`` to (episode id, index in episode, global frame)."""
        position = torch.searchsorted(self.offsets, flat, right=True) - 1
        index = flat - self.offsets[position]
        return self.episodes[position], index, self.first[position] + index

    def draw(self, count: int, generator: torch.Generator) -> torch.Tensor:
        """``count`` flat start numbers drawn uniformly with replacement."""
        return torch.randint(self.total, (count,), generator=generator)


def _resolve_cameras(dataset: EpisodeDataset, cameras: str | Sequence[str] | None) -> list[str]:
    if cameras is None:
        return list(dataset.cameras)
    if isinstance(cameras, str):
        cameras = [cameras]
    cameras = [dataset.check_camera(c) for c in cameras]
    if not cameras:
        raise ValueError("cameras must name at least one camera.")
    return cameras


def _split_episodes(dataset: EpisodeDataset, split: str | None) -> torch.Tensor:
    if split is None:
        return torch.arange(dataset.num_episodes)
    return dataset.split(split)


def _frames(dataset: EpisodeDataset, camera: str) -> torch.Tensor:
    # A plain-tensor view of the memmap skips the subclass dispatch on every gather.
    return dataset.frames(camera).as_subclass(torch.Tensor)


class EqualGapSampler(Sampler):
    """A TorchRL sampler of equal-gap triplets ``(a, a + k, a + 2k)`` inside single episodes.

    It samples rows of the dataset's storage (:meth:`EpisodeDataset.as_storage`): each sample is
    an index ``[B, 3]`` of three global frame numbers of one episode, so that a
    :class:`~torchrl.data.ReplayBuffer` over that storage returns ``[B, 3]`` frame rows;
    :class:`TripletFrames` turns them into the pretraining batch (see
    :func:`make_triplet_buffer`). The start is uniform over every valid start of the eligible
    episodes for the gap, and the gap uniform over ``gaps``.

    Args:
        dataset (EpisodeDataset): the dataset whose storage is sampled.

    Keyword Args:
        gaps (int or sequence of int): the frame gap k, or the set it is drawn from. Defaults to 10.
        split (str, optional): ``"train"`` (default), ``"heldout"`` or ``None`` for all episodes.
        seed (int): seed of the sampler's own generator. Defaults to 0.
    """

    def __init__(
        self,
        dataset: EpisodeDataset,
        *,
        gaps: int | Sequence[int] = 10,
        split: str | None = "train",
        seed: int = 0,
    ) -> None:
        super().__init__()
        gaps = [gaps] if isinstance(gaps, int) else [int(g) for g in gaps]
        if not gaps or min(gaps) < 1:
            raise ValueError(f"gaps must be positive integers, got {gaps}.")
        self.gaps = torch.tensor(gaps, dtype=torch.int64)
        episodes = _split_episodes(dataset, split)
        self._starts = [
            _Starts.build(dataset, episodes, 2 * k, f"triplets with gap {k} ({split} split)")
            for k in gaps
        ]
        self.generator = torch.Generator().manual_seed(int(seed))

    def draw(
        self, size: int, generator: torch.Generator | None = None
    ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]:
        """``size`` triplets: episode ids, start index inside the episode, gap ``[B]`` each, and the
        global frame numbers ``[B, 3]``."""
        generator = self.generator if generator is None else generator
        which = torch.randint(len(self._starts), (size,), generator=generator)
        episode = torch.empty(size, dtype=torch.int64)
        index = torch.empty(size, dtype=torch.int64)
        first = torch.empty(size, dtype=torch.int64)
        for position, starts in enumerate(self._starts):
            mask = which == position
            count = int(mask.sum())
            if count:
                episode[mask], index[mask], first[mask] = starts.locate(
                    starts.draw(count, generator)
                )
        gap = self.gaps[which]
        frames = torch.stack((first, first + gap, first + 2 * gap), dim=1)
        return episode, index, gap, frames

    def sample(self, storage: Any, batch_size: int) -> tuple[torch.Tensor, dict]:
        return self.draw(int(batch_size))[3], {}

    def state_dict(self) -> dict[str, torch.Tensor]:
        """The generator state, to resume the exact stream of samples."""
        return {"generator": self.generator.get_state()}

    def load_state_dict(self, state_dict: dict[str, torch.Tensor]) -> None:
        self.generator.set_state(state_dict["generator"])

    def _empty(self) -> None:
        pass

    def dumps(self, path: str | os.PathLike) -> None:
        torch.save(self.state_dict(), Path(path) / "equal_gap_sampler.pt")

    def loads(self, path: str | os.PathLike) -> None:
        self.load_state_dict(torch.load(Path(path) / "equal_gap_sampler.pt", weights_only=True))


class TripletFrames(Transform):
    """Replay-buffer transform: ``[B, 3]`` frame rows of one camera → the pretraining batch.

    Keys:
        - in: ``("observation", "image", camera)`` uint8 ``[B, 3, 3, H, W]``, ``episode`` and
          ``step`` int64 ``[B, 3]`` (the storage's per-frame entries).
        - out (a new TensorDict ``[B]``): ``pixels`` ``[B, 3, 3, H, W]``, ``episode``,
          ``frame_index`` (step of frame a), ``gap`` (k).
    """

    def __init__(self, camera: str) -> None:
        super().__init__()
        self.camera = camera

    def forward(self, tensordict: TensorDictBase) -> TensorDict:
        step = tensordict.get("step")
        if step.ndim != 2 or step.shape[1] != 3:
            raise ValueError(f"TripletFrames expects [B, 3] frame rows; got {tuple(step.shape)}")
        return TensorDict(
            {
                PIXELS_KEY: tensordict.get(image_key(self.camera)),
                EPISODE_KEY: tensordict.get(EPISODE_KEY)[:, 0],
                INDEX_KEY: step[:, 0],
                GAP_KEY: step[:, 1] - step[:, 0],
            },
            batch_size=step.shape[:1],
        )


def make_triplet_buffer(
    dataset: EpisodeDataset | str | os.PathLike,
    *,
    camera: str | None = None,
    batch_size: int = 32,
    gaps: int | Sequence[int] = 10,
    split: str | None = "train",
    seed: int = 0,
) -> ReplayBuffer:
    """A TorchRL :class:`~torchrl.data.ReplayBuffer` over the dataset's (TensorDict) storage that
    samples equal-gap triplets of one camera (:class:`EqualGapSampler` + :class:`TripletFrames`).

    ``buffer.sample()`` returns the same layout as :meth:`TripletSampler.sample`; the buffer only
    reads (nothing is ever written to it). It is a plain ``ReplayBuffer`` because the sampler
    indexes the dataset's frame storage, not a storage of triplets; triplets themselves can be
    stored in a ``TensorDictReplayBuffer`` (their frame index is ``frame_index``, apart from the
    buffer's own ``index``). :class:`TripletSampler` is the faster path for the training loop
    (one gather of the camera's frames, several cameras at once).
    """
    if not isinstance(dataset, EpisodeDataset):
        dataset = load_dataset(dataset)
    camera = _resolve_cameras(dataset, camera)[0]
    return ReplayBuffer(
        storage=dataset.as_storage(),
        sampler=EqualGapSampler(dataset, gaps=gaps, split=split, seed=seed),
        batch_size=batch_size,
        transform=TripletFrames(camera),
    )


class TripletSampler:
    """Draws batches of equal-gap triplets ``(a, a + k, a + 2k)`` inside single episodes.

    Each triplet picks its gap ``k`` uniformly from ``gaps``, its camera uniformly from
    ``cameras``, then a start ``a`` uniformly over the valid starts of the eligible episodes of
    ``split`` (episodes shorter than ``2k + 1`` frames are skipped, with a logged count).
    Iterating yields batches forever; :meth:`sample` draws one.

    Args:
        dataset (EpisodeDataset or path): the dataset.

    Keyword Args:
        batch_size (int, optional): triplets per batch ``B``. Defaults to ``32``.
        gaps (int or sequence of int, optional): the frame gap(s) ``k``. Defaults to ``10``.
        cameras (str or sequence of str, optional): camera(s) to draw from; all of the
            dataset's cameras by default.
        split (str, optional): ``"train"``, ``"heldout"`` or ``None`` (all episodes).
            Defaults to ``"train"``.
        seed (int, optional): seed of the sampler's ``torch.Generator``. Defaults to ``0``.

    Batches are TensorDicts of batch size ``[B]``::

        pixels   uint8 [B, 3, 3, H, W]   frames a, a + k, a + 2k
        episode  int64 [B]               episode id
        frame_index  int64 [B]           frame index of a inside its episode
        gap      int64 [B]               k
        view     int64 [B]               index into ``cameras`` (only with several cameras)

    Examples:
        >>> sampler = TripletSampler(dataset, batch_size=32, gaps=(5, 10), seed=0)
        >>> batch = sampler.sample()
        >>> batch["pixels"].shape
        torch.Size([32, 3, 3, 64, 64])
    """

    def __init__(
        self,
        dataset: EpisodeDataset | str | os.PathLike,
        *,
        batch_size: int = 32,
        gaps: int | Sequence[int] = 10,
        cameras: str | Sequence[str] | None = None,
        split: str | None = "train",
        seed: int = 0,
    ) -> None:
        if not isinstance(dataset, EpisodeDataset):
            dataset = load_dataset(dataset)
        self.dataset = dataset
        if batch_size < 1:
            raise ValueError(f"batch_size must be positive, got {batch_size}.")
        self.batch_size = int(batch_size)
        self.cameras = _resolve_cameras(dataset, cameras)
        self.split = split
        self.indices = EqualGapSampler(dataset, gaps=gaps, split=split, seed=seed)
        self.gaps = self.indices.gaps
        self._frames = [_frames(dataset, c) for c in self.cameras]
        self.generator = self.indices.generator

    def state_dict(self) -> dict[str, torch.Tensor]:
        """The generator state, to resume the exact stream of batches."""
        return {"generator": self.generator.get_state()}

    def load_state_dict(self, state: dict[str, torch.Tensor]) -> None:
        """Restores a state from :meth:`state_dict`."""
        self.generator.set_state(state["generator"])

    def sample(self, batch_size: int | None = None) -> TensorDict:
        """Draws one batch (see the class docstring for its keys)."""
        size = self.batch_size if batch_size is None else int(batch_size)
        generator = self.generator
        episode, index, gap, frames = self.indices.draw(size, generator)
        out = {EPISODE_KEY: episode, INDEX_KEY: index, GAP_KEY: gap}
        if len(self._frames) == 1:
            pixels = self._frames[0][frames.reshape(-1)]
        else:
            view = torch.randint(len(self._frames), (size,), generator=generator)
            height, width = self.dataset.resolution
            pixels = torch.empty((size, 3, 3, height, width), dtype=torch.uint8)
            for camera, source in enumerate(self._frames):
                mask = view == camera
                if mask.any():
                    pixels[mask] = source[frames[mask].reshape(-1)].unflatten(0, (-1, 3))
            out[VIEW_KEY] = view
        out[PIXELS_KEY] = pixels.reshape(size, 3, *pixels.shape[-3:])
        return TensorDict(out, batch_size=[size])

    def __iter__(self) -> Iterator[TensorDict]:
        while True:
            yield self.sample()


def sample_eval_windows(
    dataset: EpisodeDataset | str | os.PathLike,
    *,
    gap: int,
    num_segments: int,
    num_windows: int,
    camera: str,
    seed: int = 0,
    split: str | None = "heldout",
) -> TensorDict:
    """Draws distinct evaluation windows of ``num_segments * gap + 1`` frames, deterministically.

    Windows start uniformly over the valid starts of the episodes of ``split`` (held-out by
    default), drawn without replacement; if fewer than ``num_windows`` starts exist, all of them
    are returned (with a logged warning).

    Args:
        dataset (EpisodeDataset or path): the dataset.

    Keyword Args:
        gap (int): segment gap ``k``.
        num_segments (int): segments per window ``n`` (1 to 10 in the paper's protocol).
        num_windows (int): number of windows ``W``.
        camera (str): the camera to read.
        seed (int, optional): seed of the draw. Defaults to ``0``.
        split (str, optional): the split to draw from (``None``: every episode, as for a dataset
            that no model trained on). Defaults to ``"heldout"``.

    Returns:
        A TensorDict of batch size ``[W]``::

            pixels      uint8 [W, n + 1, 3, H, W]   frames a, a + k, ..., a + n k
            episode     int64 [W]
            frame_index int64 [W]                   frame index of a inside its episode
            gap         int64 [W]                   k
            action_sum  float32 [W, n, A]           sum of the k actions of each segment
                                                    (only when the dataset stores actions)
    """
    if not isinstance(dataset, EpisodeDataset):
        dataset = load_dataset(dataset)
    if gap < 1 or num_segments < 1 or num_windows < 1:
        raise ValueError(
            f"gap, num_segments and num_windows must be positive, got gap={gap}, "
            f"num_segments={num_segments}, num_windows={num_windows}."
        )
    span = gap * num_segments
    starts = _Starts.build(
        dataset,
        _split_episodes(dataset, split),
        span,
        f"evaluation windows of {num_segments} x {gap} frames ({split or 'every'} split)",
    )
    if starts.total < num_windows:
        logger.warning(
            "Only %d evaluation windows of %d frames exist in the %s split of %s; "
            "returning all of them instead of %d.",
            starts.total,
            span + 1,
            split,
            dataset.path,
            num_windows,
        )
    generator = torch.Generator().manual_seed(int(seed))
    flat = torch.randperm(starts.total, generator=generator)[:num_windows]
    episode, index, first = starts.locate(flat)
    frames = first[:, None] + gap * torch.arange(num_segments + 1)  # [W, n + 1]
    pixels = _frames(dataset, camera)[frames.reshape(-1)]
    out = {
        PIXELS_KEY: pixels.unflatten(0, frames.shape),
        EPISODE_KEY: episode,
        INDEX_KEY: index,
        GAP_KEY: torch.full_like(episode, gap),
    }
    actions = dataset.actions
    if actions is not None:
        steps = first[:, None] + torch.arange(span)  # [W, n k]
        segment_actions = actions.as_subclass(torch.Tensor)[steps.reshape(-1)]
        out["action_sum"] = segment_actions.view(len(flat), num_segments, gap, -1).sum(2)
    return TensorDict(out, batch_size=[len(flat)])


def benchmark_sampling(
    dataset: EpisodeDataset | str | os.PathLike,
    batch_size: int = 32,
    *,
    gaps: int | Sequence[int] = 10,
    cameras: str | Sequence[str] | None = None,
    num_batches: int = 200,
    seed: int = 0,
) -> float:
    """Measures :class:`TripletSampler` throughput.

    Args:
        dataset (EpisodeDataset or path): the dataset.
        batch_size (int, optional): triplets per batch. Defaults to ``32``.

    Keyword Args:
        gaps (int or sequence of int, optional): the gaps. Defaults to ``10``.
        cameras (str or sequence of str, optional): cameras; all by default.
        num_batches (int, optional): timed batches (after 5 warm-up batches). Defaults to 200.
        seed (int, optional): sampler seed. Defaults to ``0``.

    Returns:
        Triplets per second.
    """
    sampler = TripletSampler(dataset, batch_size=batch_size, gaps=gaps, cameras=cameras, seed=seed)
    for _ in range(5):
        sampler.sample()
    start = time.perf_counter()
    for _ in range(num_batches):
        sampler.sample()
    return num_batches * batch_size / (time.perf_counter() - start)
