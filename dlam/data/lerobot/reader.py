"""Import a local LeRobot-format dataset (v2.x or v3.x layout) into a dlam dataset.

Layouts and command line: :mod:`dlam.data.lerobot`.
"""

from __future__ import annotations

import json
import logging
import os
import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np
from tqdm.auto import tqdm

from dlam.data.format import incomplete_path
from dlam.data.importing import ImportReport, finish_import
from dlam.data.video import VideoDecodeError, read_video
from dlam.data.writer import EpisodeDatasetWriter

__all__ = ["import_lerobot", "lerobot_camera_name"]

logger = logging.getLogger(__name__)

_ACTION = "action"
_STATE = "observation.state"
# Frames by which a video may differ from the parquet rows (or another view) before the
# episode is skipped rather than truncated to the shortest.
_LENGTH_TOLERANCE = 2


@dataclass
class _Episode:
    """Where one LeRobot episode lives.

    Attributes:
        index: LeRobot ``episode_index``.
        task: first task string of the episode.
        videos: per video key, ``(file, from_timestamp, to_timestamp)`` (``None`` bounds for
            whole files).
        data_file: the parquet file holding its rows.
        instruction: the language instruction (LeRobot's task string; a dlam export's own).
        success: the episode outcome, when recorded (a dlam export records it).
    """

    index: int
    task: str
    videos: dict[str, tuple[Path, float | None, float | None]] = field(default_factory=dict)
    data_file: Path | None = None
    instruction: str | None = None
    success: bool | None = None


def _pyarrow(reason: str):
    try:
        import pyarrow.compute as pc
        import pyarrow.parquet as pq
    except ImportError as err:
        raise ImportError(
            f"Reading LeRobot parquet files ({reason}) needs pyarrow: pip install pyarrow."
        ) from err
    return pq, pc


def _has_pyarrow() -> bool:
    try:
        _pyarrow("probe")
    except ImportError:
        return False
    return True


def lerobot_camera_name(video_key: str) -> str:
    """Camera name of a LeRobot video feature: its last dotted part, made file-safe."""
    return re.sub(r"[^A-Za-z0-9_-]", "_", video_key.split(".")[-1])


def _read_info(src: Path) -> dict[str, Any]:
    info_file = src / "meta" / "info.json"
    if not info_file.is_file():
        raise FileNotFoundError(f"{src} is not a LeRobot dataset: {info_file} is missing.")
    with open(info_file) as f:
        return json.load(f)


def _major_version(info: dict[str, Any], src: Path) -> int:
    version = str(info.get("codebase_version", "v2.0"))
    match = re.match(r"v?(\d+)", version)
    if not match or int(match.group(1)) not in (2, 3):
        raise ValueError(
            f"{src}: LeRobot codebase_version {version!r} is not supported; supported: v2.x, v3.x."
        )
    return int(match.group(1))


def _episodes_v2(src: Path, info: dict[str, Any], video_keys: Sequence[str]) -> list[_Episode]:
    chunks_size = int(info.get("chunks_size", 1000))
    episodes_file = src / "meta" / "episodes.jsonl"
    if episodes_file.is_file():
        with open(episodes_file) as f:
            rows = [json.loads(line) for line in f if line.strip()]
    else:
        rows = [{"episode_index": i} for i in range(int(info.get("total_episodes", 0)))]
    episodes = []
    for row in rows:
        index = int(row["episode_index"])
        names = {"episode_chunk": index // chunks_size, "episode_index": index}
        tasks = row.get("tasks") or []
        text = str(tasks[0]) if tasks else "lerobot"
        # a dlam export keeps the dlam episode record (task name, instruction, outcome) here
        record = row.get("dlam") if isinstance(row.get("dlam"), dict) else {}
        episode = _Episode(
            index,
            str(record.get("task") or text),
            instruction=record.get("instruction", text) if record else text,
            success=record.get("success"),
        )
        for key in video_keys:
            file = src / info["video_path"].format(video_key=key, **names)
            episode.videos[key] = (file, None, None)
        if info.get("data_path"):
            episode.data_file = src / info["data_path"].format(**names)
        episodes.append(episode)
    return episodes


def _episodes_v3(src: Path, info: dict[str, Any], video_keys: Sequence[str]) -> list[_Episode]:
    pq, _ = _pyarrow("the v3 episode table meta/episodes/")
    files = sorted((src / "meta" / "episodes").rglob("*.parquet"))
    if not files:
        raise FileNotFoundError(f"{src}: no meta/episodes/**/*.parquet in a v3 LeRobot dataset.")
    episodes = []
    for file in files:
        for row in pq.read_table(file).to_pylist():
            tasks = row.get("tasks") or []
            text = str(tasks[0]) if tasks else "lerobot"
            episode = _Episode(int(row["episode_index"]), text, instruction=text)
            for key in video_keys:
                prefix = f"videos/{key}/"
                path = info["video_path"].format(
                    video_key=key,
                    chunk_index=row[prefix + "chunk_index"],
                    file_index=row[prefix + "file_index"],
                )
                episode.videos[key] = (
                    src / path,
                    row[prefix + "from_timestamp"],
                    row[prefix + "to_timestamp"],
                )
            episode.data_file = src / info["data_path"].format(
                chunk_index=row["data/chunk_index"], file_index=row["data/file_index"]
            )
            episodes.append(episode)
    return sorted(episodes, key=lambda e: e.index)


@lru_cache(maxsize=2)
def _read_table(file: Path, columns: tuple[str, ...]):
    pq, _ = _pyarrow("actions and states")
    return pq.read_table(file, columns=list(columns))


def _column(table, name: str) -> np.ndarray:
    column = table.column(name).combine_chunks()
    if hasattr(column, "flatten"):
        column = column.flatten()
    return column.to_numpy(zero_copy_only=False).astype(np.float32).reshape(len(table), -1)


def _rows(episode: _Episode, names: tuple[str, ...]) -> dict[str, np.ndarray]:
    """The episode's parquet columns ``names``, each float32 ``[T, D]``, in frame order."""
    pq, pc = _pyarrow("actions and states")
    if episode.data_file is None or not episode.data_file.is_file():
        raise FileNotFoundError(f"parquet file {episode.data_file} is missing")
    schema_names = set(pq.read_schema(episode.data_file).names)
    missing = [n for n in names if n not in schema_names]
    if missing:
        raise KeyError(
            f"{episode.data_file} has no column {missing}; columns: {sorted(schema_names)}"
        )
    extra = tuple(n for n in ("episode_index", "frame_index") if n in schema_names)
    table = _read_table(episode.data_file, names + extra)
    if "episode_index" in extra:
        table = table.filter(pc.equal(table["episode_index"], episode.index))
    if "frame_index" in extra:
        table = table.sort_by("frame_index")
    return {name: _column(table, name) for name in names}


def _align(lengths: dict[str, int], source: str) -> int:
    """The common length of an episode's streams, or ``ValueError`` if they disagree."""
    shortest, longest = min(lengths.values()), max(lengths.values())
    if longest - shortest > _LENGTH_TOLERANCE:
        raise ValueError(f"streams of {source} disagree on the length: {lengths}")
    if longest != shortest:
        logger.info("%s: streams have lengths %s; truncating to %d.", source, lengths, shortest)
    return shortest


def import_lerobot(
    src: str | os.PathLike,
    dst: str | os.PathLike,
    *,
    resolution: int | tuple[int, int],
    video_keys: Sequence[str] | None = None,
    crop: str = "center",
    with_actions: bool | None = None,
    heldout_fraction: float = 0.1,
    split_seed: int = 0,
    resume: bool = False,
    overwrite: bool = False,
    progress: bool = False,
) -> ImportReport:
    """Imports a local LeRobot dataset (layouts in the module docstring).

    Args:
        src (str or PathLike): the LeRobot dataset root (holding ``meta/info.json``).
        dst (str or PathLike): dataset directory to write.

    Keyword Args:
        resolution (int or (int, int)): stored frame size ``H`` or ``(H, W)``.
        video_keys (sequence of str, optional): video features to import; all by default.
        crop (str, optional): ``"center"`` or ``"none"``. Defaults to ``"center"``.
        with_actions (bool, optional): import ``action`` / ``observation.state``. ``None``
            (default) imports them when pyarrow is installed and logs a warning otherwise;
            ``True`` raises ``ImportError`` without pyarrow; ``False`` imports frames only.
        heldout_fraction (float, optional): held-out fraction. Defaults to ``0.1``.
        split_seed (int, optional): split seed. Defaults to ``0``.
        resume (bool, optional): continue an interrupted import.
        overwrite (bool, optional): replace an existing dataset at ``dst``.
        progress (bool, optional): show a tqdm bar. Defaults to ``False``.

    Returns:
        An :class:`~dlam.data.ImportReport`; episodes whose video cannot be decoded, or whose
        streams disagree on the length, are skipped and listed there.
    """
    src, dst = Path(src), Path(dst)
    info = _read_info(src)
    version = _major_version(info, src)
    features: dict[str, Any] = info.get("features", {})
    available = [k for k, f in features.items() if f.get("dtype") == "video"]
    if not available:
        raise ValueError(f"{src} has no video features (features: {sorted(features)}).")
    video_keys = list(available if video_keys is None else video_keys)
    unknown = [k for k in video_keys if k not in available]
    if unknown or not video_keys:
        raise KeyError(f"Unknown LeRobot video keys {unknown} in {src}; available: {available}.")
    cameras = {key: lerobot_camera_name(key) for key in video_keys}
    if len(set(cameras.values())) != len(cameras):
        raise ValueError(f"Video keys {video_keys} map to clashing camera names {cameras}.")

    columns = tuple(n for n in (_ACTION, _STATE) if n in features)
    if with_actions is None:
        with_actions = bool(columns) and _has_pyarrow()
        if columns and not with_actions:
            logger.warning(
                "pyarrow is not installed: importing %s frames only, without %s "
                "(pip install pyarrow to import them).",
                src,
                list(columns),
            )
    elif with_actions:
        _pyarrow("actions and states")
    if not with_actions:
        columns = ()
    episodes = (_episodes_v2 if version == 2 else _episodes_v3)(src, info, video_keys)

    report = ImportReport(dst)
    writer = EpisodeDatasetWriter(
        dst,
        cameras=list(cameras.values()),
        resolution=resolution,
        fps=float(info["fps"]),
        heldout_fraction=heldout_fraction,
        split_seed=split_seed,
        resume=resume and incomplete_path(dst).exists(),
        overwrite=overwrite,
        info={
            "source": "lerobot",
            "src": str(src),
            "codebase_version": info.get("codebase_version"),
            "video_keys": video_keys,
            "crop": crop,
        },
    )
    done = writer.sources
    report.resumed = len(writer.episodes)
    try:
        for episode in tqdm(
            episodes, desc=f"import {src.name}", unit="episode", disable=not progress
        ):
            source = f"episode_{episode.index:06d}"
            if source in done:
                continue
            try:
                frames = {
                    cameras[key]: read_video(
                        file, resolution=resolution, crop=crop, start_time=start, end_time=end
                    ).frames
                    for key, (file, start, end) in episode.videos.items()
                }
                rows = _rows(episode, columns) if columns else {}
                lengths = {name: len(v) for name, v in {**frames, **rows}.items()}
                length = _align(lengths, source)
            except (VideoDecodeError, FileNotFoundError, ValueError, KeyError) as err:
                report.skip(source, str(err))
                continue
            writer.add_episode(
                {name: value[:length] for name, value in frames.items()},
                task=episode.task,
                instruction=episode.instruction,
                success=episode.success,
                actions=rows[_ACTION][:length] if _ACTION in rows else None,
                states=rows[_STATE][:length] if _STATE in rows else None,
                source=source,
            )
            report.imported += 1
    except BaseException as err:
        writer.abort(type(err).__name__)
        raise
    finally:
        _read_table.cache_clear()
    finish_import(writer, report, str(src))
    return report
