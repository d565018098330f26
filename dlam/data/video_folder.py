"""Import a folder of action-free video files (one file, one episode) into a dlam dataset."""

from __future__ import annotations

import logging
import os
from collections.abc import Sequence
from pathlib import Path

from tqdm.auto import tqdm

from dlam.data.format import incomplete_path
from dlam.data.importing import ImportReport, finish_import
from dlam.data.video import VIDEO_EXTENSIONS, VideoDecodeError, read_video
from dlam.data.writer import EpisodeDatasetWriter

__all__ = ["import_video_folder"]

logger = logging.getLogger(__name__)

#: Frame rate assumed for a file that declares none, when ``fps`` is not given.
DEFAULT_FPS = 30.0


def _task(file: Path, src: Path) -> str:
    parent = file.parent.relative_to(src).as_posix()
    return src.name if parent == "." else parent


def import_video_folder(
    src: str | os.PathLike,
    dst: str | os.PathLike,
    *,
    resolution: int | tuple[int, int],
    camera: str = "video",
    fps: float | None = None,
    crop: str = "center",
    extensions: Sequence[str] = VIDEO_EXTENSIONS,
    heldout_fraction: float = 0.1,
    split_seed: int = 0,
    resume: bool = False,
    overwrite: bool = False,
    progress: bool = False,
) -> ImportReport:
    """Imports every video file under ``src`` (recursively, sorted) as one episode each.

    Frames are centre-cropped (see ``crop``) and resized to ``resolution``. The task of an
    episode is its file's folder relative to ``src`` (``src``'s own name for files at the top),
    which stratifies the train/held-out split. Files that cannot be decoded are skipped, logged,
    counted in the report and listed in ``metadata["info"]["skipped"]``.

    Args:
        src (str or PathLike): folder of videos.
        dst (str or PathLike): dataset directory to write.

    Keyword Args:
        resolution (int or (int, int)): stored frame size ``H`` or ``(H, W)``.
        camera (str, optional): camera name of the frames. Defaults to ``"video"``.
        fps (float, optional): stored frame rate; faster videos drop frames to it. By default
            the rate of the first readable file (later files are brought down to it).
        crop (str, optional): ``"center"`` or ``"none"`` (stretch). Defaults to ``"center"``.
        extensions (sequence of str, optional): file suffixes to import.
        heldout_fraction (float, optional): held-out fraction. Defaults to ``0.1``.
        split_seed (int, optional): split seed. Defaults to ``0``.
        resume (bool, optional): continue an interrupted import, skipping files already in it.
        overwrite (bool, optional): replace an existing dataset at ``dst``.
        progress (bool, optional): show a tqdm bar. Defaults to ``False``.

    Returns:
        An :class:`~dlam.data.ImportReport`.

    Raises:
        NotADirectoryError: ``src`` is not a folder.
        FileNotFoundError: ``src`` holds no file with one of ``extensions``.
        ValueError: no file could be decoded.
    """
    src, dst = Path(src), Path(dst)
    if not src.is_dir():
        raise NotADirectoryError(f"Video folder {src} does not exist or is not a directory.")
    suffixes = {e.lower() for e in extensions}
    files = sorted(p for p in src.rglob("*") if p.is_file() and p.suffix.lower() in suffixes)
    if not files:
        raise FileNotFoundError(f"No video files ({', '.join(sorted(suffixes))}) under {src}.")
    report = ImportReport(dst)
    settings = {
        "resolution": resolution,
        "heldout_fraction": heldout_fraction,
        "split_seed": split_seed,
        "overwrite": overwrite,
        "info": {"source": "video_folder", "src": str(src), "crop": crop},
    }
    writer = None
    done: set[str] = set()
    if resume and incomplete_path(dst).exists():
        writer = EpisodeDatasetWriter(dst, cameras=[camera], fps=fps, resume=True, **settings)
        done = writer.sources
        report.resumed = len(writer.episodes)
    try:
        for file in tqdm(files, desc=f"import {src.name}", unit="video", disable=not progress):
            source = file.relative_to(src).as_posix()
            if source in done:
                continue
            target_fps = fps if writer is None else writer.fps
            try:
                video = read_video(file, resolution=resolution, crop=crop, fps=target_fps)
            except VideoDecodeError as err:
                report.skip(source, str(err))
                continue
            if writer is None:
                dataset_fps = fps or video.fps
                if dataset_fps is None:
                    logger.warning("%s declares no frame rate; storing %s fps.", file, DEFAULT_FPS)
                    dataset_fps = DEFAULT_FPS
                writer = EpisodeDatasetWriter(
                    dst, cameras=[camera], fps=dataset_fps, resume=resume, **settings
                )
            elif video.fps is not None and video.fps < writer.fps - 1e-3:
                logger.warning(
                    "%s runs at %.3g fps, below the dataset's %.3g fps: stored as is.",
                    source,
                    video.fps,
                    writer.fps,
                )
            writer.add_episode({camera: video.frames}, task=_task(file, src), source=source)
            report.imported += 1
    except BaseException as err:
        if writer is not None:
            writer.abort(type(err).__name__)
        raise
    finish_import(writer, report, str(src))
    return report
