"""Read access to a finished dlam episode dataset (layout in :mod:`dlam.data.format`)."""

from __future__ import annotations

import hashlib
import json
import os
from functools import cached_property
from pathlib import Path
from typing import Any

import torch
from tensordict import TensorDict
from torchrl.data import TensorStorage

from dlam.data.format import (
    FRAMES_DIR,
    SPLITS,
    DatasetFormatError,
    EpisodeRecord,
    read_metadata,
)
from dlam.keys import ACTION_KEY, STATE_KEY, image_key

__all__ = ["EpisodeDataset", "load_dataset"]


class EpisodeDataset:
    """A finished episode dataset, memory-mapped (loading copies no frames).

    Attributes:
        path (Path): the dataset directory.
        metadata (dict): the parsed ``metadata.json``.
        episodes (list of EpisodeRecord): the episode table, indexed by episode id.
        data (TensorDict): all frames, batch ``[N]``, memory-mapped; keys
            ``("observation", "image", <camera>)`` uint8 ``[N, 3, H, W]``, ``episode`` and
            ``step`` int64 ``[N]``, and when stored ``("observation", "state")`` float32
            ``[N, S]`` and ``action`` float32 ``[N, A]``.

    Use :meth:`load` (or :func:`load_dataset`) to open one.
    """

    def __init__(self, path: Path, metadata: dict[str, Any], data: TensorDict) -> None:
        self.path = path
        self.metadata = metadata
        self.data = data
        self.episodes = [EpisodeRecord(**e) for e in metadata["episodes"]]

    @classmethod
    def load(cls, path: str | os.PathLike) -> EpisodeDataset:
        """Opens the dataset at ``path``.

        Raises:
            IncompleteDatasetError: the dataset's writer has not finished.
            DatasetFormatError: ``path`` is not a dlam episode dataset, or its frames do not
                match its metadata.
        """
        path = Path(path)
        metadata = read_metadata(path)
        try:
            data = TensorDict.load_memmap(path / FRAMES_DIR)
        except (OSError, RuntimeError, KeyError, ValueError) as err:
            raise DatasetFormatError(f"Cannot read the frames of {path}: {err}") from err
        if data.batch_size != torch.Size([metadata["num_frames"]]):
            raise DatasetFormatError(
                f"{path}: frames have batch size {list(data.batch_size)}, the metadata records "
                f"{metadata['num_frames']} frames."
            )
        return cls(path, metadata, data)

    # -- description --------------------------------------------------------------------------

    @property
    def cameras(self) -> tuple[str, ...]:
        """Camera names."""
        return tuple(self.metadata["cameras"])

    @property
    def resolution(self) -> tuple[int, int]:
        """Frame size ``(H, W)``."""
        return tuple(self.metadata["resolution"])

    @property
    def fps(self) -> float:
        """Frame rate."""
        return self.metadata["fps"]

    @property
    def tasks(self) -> tuple[str, ...]:
        """Task names, in order of first appearance."""
        return tuple(self.metadata["tasks"])

    @property
    def num_frames(self) -> int:
        """Total number of frames ``N``."""
        return self.metadata["num_frames"]

    @property
    def num_episodes(self) -> int:
        """Number of episodes."""
        return len(self.episodes)

    def __len__(self) -> int:
        return self.num_frames

    def __repr__(self) -> str:
        return (
            f"{type(self).__name__}(path={str(self.path)!r}, episodes={self.num_episodes}, "
            f"frames={self.num_frames}, cameras={list(self.cameras)}, "
            f"resolution={list(self.resolution)}, actions={self.has_actions})"
        )

    @cached_property
    def starts(self) -> torch.Tensor:
        """First-frame offset of each episode, int64 ``[E]``."""
        return torch.tensor([e.start for e in self.episodes], dtype=torch.int64)

    @cached_property
    def lengths(self) -> torch.Tensor:
        """Length of each episode, int64 ``[E]``."""
        return torch.tensor([e.length for e in self.episodes], dtype=torch.int64)

    # -- frames -------------------------------------------------------------------------------

    def check_camera(self, camera: str) -> str:
        """Returns ``camera`` if the dataset has it, else raises ``KeyError`` listing cameras."""
        if camera not in self.cameras:
            raise KeyError(
                f"Unknown camera {camera!r} in {self.path}; available: {list(self.cameras)}."
            )
        return camera

    def frames(self, camera: str) -> torch.Tensor:
        """Memory-mapped frames of one camera, uint8 ``[N, 3, H, W]``."""
        return self.data.get(image_key(self.check_camera(camera)))

    @property
    def has_actions(self) -> bool:
        """Whether ``action`` is stored."""
        return ACTION_KEY in self.data.keys()

    @property
    def actions(self) -> torch.Tensor | None:
        """Actions float32 ``[N, A]`` (action ``t`` taken at frame ``t``), or ``None``."""
        return self.data.get(ACTION_KEY, None)

    @property
    def states(self) -> torch.Tensor | None:
        """States float32 ``[N, S]``, or ``None``."""
        return self.data.get(STATE_KEY, None)

    def _record(self, episode: int) -> EpisodeRecord:
        if not 0 <= int(episode) < self.num_episodes:
            raise IndexError(
                f"Episode {episode} out of range: {self.path} has {self.num_episodes} episodes."
            )
        return self.episodes[int(episode)]

    def episode_slice(self, episode: int) -> slice:
        """The frame range of ``episode`` inside the concatenated frames."""
        record = self._record(episode)
        return slice(record.start, record.stop)

    def episode(self, episode: int) -> TensorDict:
        """All stored keys of one episode, batch ``[T]`` (memory-mapped view)."""
        return self.data[self.episode_slice(episode)]

    def split(self, name: str) -> torch.Tensor:
        """Ids of the episodes in split ``name`` (``"train"`` or ``"heldout"``), int64 ``[E']``."""
        if name not in SPLITS:
            raise KeyError(f"Unknown split {name!r}; valid splits: {list(SPLITS)}.")
        return torch.tensor([e.id for e in self.episodes if e.split == name], dtype=torch.int64)

    def content_digest(self, *, chunk_frames: int = 4096) -> str:
        """The sha256 (hex) of what the dataset holds: every stored key's name, dtype, shape and
        values, in key order, then the episode table. Two collections that wrote the same frames,
        actions, states and episodes have the same digest wherever they live, so runs of
        different sessions can be checked to have read the same data. Reads every frame once
        (``chunk_frames`` at a time); nothing is written.
        """
        digest = hashlib.sha256()
        keys = sorted(self.data.keys(include_nested=True, leaves_only=True), key=str)
        for key in keys:
            value = self.data.get(key)
            digest.update(f"{key}|{value.dtype}|{list(value.shape)}\n".encode())
            for start in range(0, value.shape[0], chunk_frames):
                digest.update(value[start : start + chunk_frames].contiguous().numpy().tobytes())
        table = [e.to_json() for e in self.episodes]
        digest.update(json.dumps(table, sort_keys=True).encode())
        return digest.hexdigest()

    def as_storage(self) -> TensorStorage:
        """The frames as a TorchRL :class:`~torchrl.data.TensorStorage` (no copy)."""
        return TensorStorage(self.data)


def load_dataset(path: str | os.PathLike) -> EpisodeDataset:
    """Opens the dataset at ``path``; see :meth:`EpisodeDataset.load`."""
    return EpisodeDataset.load(path)
