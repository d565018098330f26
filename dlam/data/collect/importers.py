"""The ``video_folder`` and ``lerobot`` collection sources: imports of existing video.

Thin adapters of :func:`~dlam.data.import_video_folder` and :func:`~dlam.data.import_lerobot`
to the source contract of :mod:`dlam.data.collect.base` (a finished dataset is left alone, an
interrupted import resumes by default). They read the shared options ``resolution``,
``heldout_fraction``, ``split_seed``, ``resume``, ``overwrite``, ``progress`` (and ``fps``, the
video folder); the simulator options (episodes, cameras, step limit, seed) do not apply.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from dlam.data.collect.base import COLLECTION_SOURCES, CollectOptions
from dlam.data.importing import ImportReport
from dlam.data.lerobot import import_lerobot
from dlam.data.video_folder import import_video_folder

__all__ = ["collect_lerobot", "collect_video_folder"]


def _import(
    importer: Callable[..., ImportReport],
    source: str,
    src: str | Path | None,
    opts: CollectOptions,
    **settings: Any,
) -> Path:
    """Runs ``importer`` from ``src`` into ``opts.path`` unless a finished dataset is there."""
    if src is None:
        raise ValueError(f"data={source} needs data.src (the folder to import).")
    if opts.finished():
        return opts.path
    report = importer(
        src,
        opts.path,
        resume=opts.resume,
        overwrite=opts.overwrite,
        progress=opts.progress,
        resolution=opts.resolution,
        heldout_fraction=opts.heldout_fraction,
        split_seed=opts.split_seed,
        **settings,
    )
    return report.path


@COLLECTION_SOURCES.register("video_folder")
def collect_video_folder(
    path: str | Path,
    *,
    src: str | Path | None = None,
    camera: str = "video",
    crop: str = "center",
    **options: Any,
) -> Path:
    """Imports a folder of video files (one file per episode) into a dataset.

    Args:
        path (str or Path): dataset directory to write.

    Keyword Args:
        src (str or Path): the folder to import (required).
        camera (str, optional): the camera name the frames are stored under. Defaults to
            ``"video"``.
        crop (str, optional): ``"center"`` (square crop) or ``"none"`` (stretch).
        **options: the shared :class:`~dlam.data.CollectOptions`; ``fps=None`` is the first
            readable file's frame rate.

    Returns:
        The dataset path.

    Raises:
        ValueError: without ``src``; see :func:`~dlam.data.import_video_folder`.
    """
    opts = CollectOptions.create(path, {}, options)
    return _import(
        import_video_folder, "video_folder", src, opts, camera=camera, fps=opts.fps, crop=crop
    )


@COLLECTION_SOURCES.register("lerobot")
def collect_lerobot(
    path: str | Path,
    *,
    src: str | Path | None = None,
    video_keys: Sequence[str] | None = None,
    crop: str = "center",
    with_actions: bool | None = None,
    **options: Any,
) -> Path:
    """Imports a local LeRobot-format dataset (v2.x or v3.x layout) into a dataset.

    Args:
        path (str or Path): dataset directory to write.

    Keyword Args:
        src (str or Path): the LeRobot dataset root, holding ``meta/info.json`` (required).
        video_keys (sequence of str, optional): the video features to import; ``None``: all.
        crop (str, optional): ``"center"`` (square crop) or ``"none"`` (stretch).
        with_actions (bool, optional): import actions and states; ``None``: when pyarrow is
            installed.
        **options: the shared :class:`~dlam.data.CollectOptions`.

    Returns:
        The dataset path.

    Raises:
        ValueError: without ``src``; see :func:`~dlam.data.import_lerobot`.
    """
    opts = CollectOptions.create(path, {}, options)
    return _import(
        import_lerobot,
        "lerobot",
        src,
        opts,
        video_keys=video_keys,
        crop=crop,
        with_actions=with_actions,
    )
