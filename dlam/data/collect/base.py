"""What every collection source shares: its options, the source registry, the finished check.

A collection source writes one episode dataset (:mod:`dlam.data.format`) at a path: simulator
sources roll scripted experts (``metaworld``, ``robosuite``, ``libero``), importers read
existing video (``video_folder``, ``lerobot``). Each is a function registered in
:data:`COLLECTION_SOURCES` under its ``data.source`` name (``dlam/configs/data/<name>.yaml``)::

    collect(path, *, <the source's own options>, **options) -> Path

where ``options`` are the fields of :class:`CollectOptions` (every field but ``path``); each
source fills the fields it leaves unset with its own defaults (its cameras, step limit, frame
rate). A finished dataset at ``path`` is left alone unless ``overwrite=True``; an interrupted
run (``<path>.incomplete``) resumes after its last complete episode unless ``resume=False``.
"""

from __future__ import annotations

import dataclasses
import logging
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from dlam.data.format import read_metadata
from dlam.registry import Registry

__all__ = ["COLLECTION_SOURCES", "CollectOptions"]

logger = logging.getLogger(__name__)

#: ``data.source`` -> collection function ``(path, **options) -> Path`` (see the module doc).
COLLECTION_SOURCES: Registry[Callable[..., Path]] = Registry("data.source", plural="sources")


@dataclass(frozen=True)
class CollectOptions:
    """The options every collection source shares (the common keys of ``configs/data/*.yaml``).

    Values are kept as given (an ``int`` frame rate stays an ``int`` in the metadata). The
    importers read ``path``, ``resolution``, ``heldout_fraction``, ``split_seed``, ``resume``,
    ``overwrite`` and ``progress`` (and ``fps``, the video folder); the rest are the simulator
    sources'.

    Attributes:
        path (Path): the dataset directory to write.
        episodes_per_task (int): episodes rolled per task. Defaults to ``10``.
        cameras (sequence of str): cameras rendered, in dataset order; ``None``: the source's.
        resolution (int): square frame side in pixels. Defaults to ``64``.
        max_episode_steps (int): steps per episode; ``None``: the source's limit (per task
            or per suite).
        seed (int): base seed of :func:`~dlam.data.episode_seed`. Defaults to ``0``.
        fps (float): frame rate written to the metadata; ``None``: the source's rate.
        heldout_fraction (float): held-out fraction of the episodes, stratified per task.
            Defaults to ``0.1``.
        split_seed (int): seed of the train / held-out split. Defaults to ``0``.
        resume (bool): continue ``<path>.incomplete``. Defaults to ``True``.
        overwrite (bool): replace a finished dataset at ``path``. Defaults to ``False``.
        progress (bool): show a tqdm bar. Defaults to ``True``.
    """

    path: Path
    episodes_per_task: int = 10
    cameras: Sequence[str] | None = None
    resolution: int = 64
    max_episode_steps: int | None = None
    seed: int = 0
    fps: float | None = None
    heldout_fraction: float = 0.1
    split_seed: int = 0
    resume: bool = True
    overwrite: bool = False
    progress: bool = True

    @classmethod
    def create(
        cls, path: str | Path, defaults: Mapping[str, Any], options: Mapping[str, Any]
    ) -> CollectOptions:
        """The options of one collection: ``options`` over the source's ``defaults``.

        Args:
            path (str or Path): the dataset directory.
            defaults (mapping): the source's defaults of some fields (its cameras, ...).
            options (mapping): the fields the caller set.

        Raises:
            TypeError: ``options`` names a field :class:`CollectOptions` does not have (the
                message lists the shared options).
        """
        names = [f.name for f in dataclasses.fields(cls) if f.name != "path"]
        unknown = sorted(set(options) - set(names))
        if unknown:
            raise TypeError(
                f"unknown collection options {unknown}; valid: the source's own options and the "
                f"shared ones {names}"
            )
        return cls(Path(path), **{**defaults, **options})

    def rollout_arguments(self) -> dict[str, Any]:
        """The keyword arguments of :func:`~dlam.data.collect_expert_rollouts` these options
        set (all but ``tasks``, ``max_episode_steps`` and ``info``, which the source resolves)."""
        values = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        del values["path"], values["max_episode_steps"]
        return values

    def finished(self) -> bool:
        """Whether :attr:`path` holds a finished dataset to keep (``overwrite`` unset).

        Raises:
            DatasetFormatError: ``path`` exists but is not a dataset (nothing is overwritten).
            IncompleteDatasetError: ``path`` holds a dataset whose writer has not finished.
        """
        if self.overwrite or not self.path.exists():
            return False
        read_metadata(self.path)
        logger.info(
            "%s already holds a finished dataset; nothing to do (overwrite=true redoes it).",
            self.path,
        )
        return True
