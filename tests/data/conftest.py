"""Fixtures of the dlam.data tests (helpers in ``datagen``)."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path

import pytest
from datagen import CAMERAS, RES, write_coded_episodes

from dlam.data import EpisodeDataset, EpisodeDatasetWriter, load_dataset


@pytest.fixture
def make_dataset(tmp_path: Path) -> Callable[..., EpisodeDataset]:
    """``make_dataset(lengths, tasks=None, cameras=CAMERAS, actions=True, **writer_kwargs)``."""
    count = iter(range(1000))

    def make(
        lengths: Sequence[int],
        tasks: Sequence[str] | None = None,
        *,
        cameras: Sequence[str] = CAMERAS,
        actions: bool = True,
        **kwargs,
    ) -> EpisodeDataset:
        tasks = tasks or [f"task{i % 3}" for i in range(len(lengths))]
        path = tmp_path / f"dataset{next(count)}"
        kwargs.setdefault("heldout_fraction", 0.25)
        with EpisodeDatasetWriter(
            path, cameras=list(cameras), resolution=RES, fps=10, **kwargs
        ) as writer:
            write_coded_episodes(writer, lengths, tasks, actions)
        return load_dataset(path)

    return make
