"""Import a local LeRobot-format dataset (v2.x or v3.x layout) into a dlam dataset, and export a
dlam dataset as a LeRobot ``v2.1`` dataset (:func:`export_lerobot`).

LeRobot layouts read here::

    v2.x  meta/info.json, meta/episodes.jsonl, meta/tasks.jsonl,
          data/chunk-XXX/episode_XXXXXX.parquet,
          videos/chunk-XXX/<video_key>/episode_XXXXXX.mp4              (one file per episode)
    v3.x  meta/info.json, meta/episodes/chunk-XXX/file-XXX.parquet,
          data/chunk-XXX/file-XXX.parquet,
          videos/<video_key>/chunk-XXX/file-XXX.mp4                     (episodes concatenated)

The file names come from the ``video_path`` / ``data_path`` templates of ``meta/info.json``.
Video features become cameras (``observation.images.top`` -> ``top``); ``action`` and
``observation.state`` come from the parquet files, which needs ``pyarrow``. A v2 dataset
imports frames-only without it.

:func:`export_lerobot` writes the ``v2.1`` layout (one parquet and one mp4 per episode and
camera, the layout :func:`import_lerobot` reads without re-cutting concatenated videos) with the
dlam episode record alongside LeRobot's, so an export imports back to the same episodes, tasks,
instructions, actions and states (frames within the codec's error, or exact with
``codec="h264_lossless"``). Command line::

    python -m dlam.data.lerobot export data/mw data/mw_lerobot [--fps 20] [--codec h264]
    python -m dlam.data.lerobot import data/mw_lerobot data/mw_back [--resolution 64]
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import re
import shutil
from collections.abc import Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np
import torch
from tqdm.auto import tqdm

from dlam.data.dataset import EpisodeDataset, load_dataset
from dlam.data.format import EpisodeRecord, incomplete_path
from dlam.data.importing import ImportReport, finish_import
from dlam.data.video import VideoDecodeError, read_video
from dlam.data.writer import EpisodeDatasetWriter

__all__ = [
    "EXPORT_CODECS",
    "LEROBOT_EXPORT_VERSION",
    "export_lerobot",
    "import_lerobot",
    "lerobot_camera_name",
    "main",
]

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


# -- export ------------------------------------------------------------------------------------

#: The LeRobot layout :func:`export_lerobot` writes (one parquet and one mp4 per episode and
#: camera; :func:`import_lerobot` reads it back).
LEROBOT_EXPORT_VERSION = "v2.1"
#: Prefix of the LeRobot video feature of a dlam camera: ``observation.images.<camera>``.
IMAGE_FEATURE_PREFIX = "observation.images."
#: Episodes per chunk directory.
CHUNKS_SIZE = 1000
_DATA_PATH = "data/chunk-{episode_chunk:03d}/episode_{episode_index:06d}.parquet"
_VIDEO_PATH = "videos/chunk-{episode_chunk:03d}/{video_key}/episode_{episode_index:06d}.mp4"


@dataclass(frozen=True)
class _Codec:
    """An encoder setting of :data:`EXPORT_CODECS`."""

    encoder: str  # the FFmpeg encoder
    name: str  # ``video.codec`` in info.json
    pix_fmt: str
    options: tuple[tuple[str, str], ...]
    lossless: bool


#: Video codecs of :func:`export_lerobot`: ``h264`` (libx264, yuv420p, crf 18: LeRobot readers'
#: most portable choice, even frame sizes only), ``h264_lossless`` (libx264rgb, rgb24, crf 0:
#: bit-exact frames, larger files), ``av1`` (libsvtav1, yuv420p: LeRobot's own default). The
#: lossy ones put a keyframe every 2 frames (``g=2``, as LeRobot encodes) for fast seeking.
EXPORT_CODECS: dict[str, _Codec] = {
    "h264": _Codec("libx264", "h264", "yuv420p", (("crf", "18"), ("g", "2")), False),
    "h264_lossless": _Codec(
        "libx264rgb", "h264", "rgb24", (("crf", "0"), ("preset", "veryfast")), True
    ),
    "av1": _Codec("libsvtav1", "av1", "yuv420p", (("g", "2"),), False),
}


def _write_episode_video(file: Path, frames: np.ndarray, *, fps: Fraction, codec: _Codec) -> None:
    """Encodes uint8 ``[T, H, W, 3]`` frames into ``file`` (PyAV)."""
    import av

    file.parent.mkdir(parents=True, exist_ok=True)
    with av.open(str(file), "w") as container:
        stream = container.add_stream(codec.encoder, rate=fps, options=dict(codec.options))
        stream.height, stream.width = frames.shape[1:3]
        stream.pix_fmt = codec.pix_fmt
        for frame in frames:
            picture = av.VideoFrame.from_ndarray(np.ascontiguousarray(frame), format="rgb24")
            for packet in stream.encode(picture):
                container.mux(packet)
        for packet in stream.encode():
            container.mux(packet)


def _feature_stats(values: np.ndarray) -> dict[str, Any]:
    """LeRobot statistics of rows ``[N, *shape]``: ``min``, ``max``, ``mean``, ``std`` (the
    feature's shape) and ``count`` (``[1]``)."""
    x = values.astype(np.float64)
    return {
        "min": x.min(0).tolist(),
        "max": x.max(0).tolist(),
        "mean": x.mean(0).tolist(),
        "std": x.std(0).tolist(),
        "count": [int(len(x))],
    }


def _image_stats(frames: torch.Tensor) -> dict[str, Any]:
    """Per-channel statistics of uint8 frames ``[T, 3, H, W]`` in [0, 1], shape ``[3, 1, 1]``
    (accumulated over blocks of frames, so a long episode is not copied as floats at once)."""
    total = torch.zeros(3, dtype=torch.float64)
    squares = torch.zeros(3, dtype=torch.float64)
    low = torch.full((3,), 255, dtype=torch.uint8)
    high = torch.zeros(3, dtype=torch.uint8)
    for block in frames.split(64):
        x = block.double()
        total += x.sum(dim=(0, 2, 3))
        squares += x.square().sum(dim=(0, 2, 3))
        low = torch.minimum(low, block.amin(dim=(0, 2, 3)))
        high = torch.maximum(high, block.amax(dim=(0, 2, 3)))
    n = frames.shape[0] * frames.shape[2] * frames.shape[3]
    mean = total / n
    std = (squares / n - mean.square()).clamp_min(0).sqrt()
    per_channel = {"min": low.double(), "max": high.double(), "mean": mean, "std": std}
    out: dict[str, Any] = {k: (v / 255.0)[:, None, None].tolist() for k, v in per_channel.items()}
    out["count"] = [int(len(frames))]
    return out


def _merge_stats(parts: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Pooled statistics of several episodes' :func:`_feature_stats` (exact for mean and std)."""
    counts = np.array([p["count"][0] for p in parts], dtype=np.float64)
    means = np.stack([np.asarray(p["mean"], dtype=np.float64) for p in parts])
    stds = np.stack([np.asarray(p["std"], dtype=np.float64) for p in parts])
    w = (counts / counts.sum()).reshape(-1, *([1] * (means.ndim - 1)))
    mean = (w * means).sum(0)
    var = (w * (stds**2 + (means - mean) ** 2)).sum(0)
    return {
        "min": np.min([np.asarray(p["min"]) for p in parts], axis=0).tolist(),
        "max": np.max([np.asarray(p["max"]) for p in parts], axis=0).tolist(),
        "mean": mean.tolist(),
        "std": np.sqrt(var).tolist(),
        "count": [int(counts.sum())],
    }


def _vector_feature(width: int) -> dict[str, Any]:
    return {"dtype": "float32", "shape": [width], "names": None}


def _write_jsonl(file: Path, rows: Sequence[dict[str, Any]]) -> None:
    file.write_text("".join(json.dumps(row) + "\n" for row in rows))


def export_lerobot(
    src: str | os.PathLike,
    dst: str | os.PathLike,
    *,
    fps: float | None = None,
    codec: str = "h264",
    overwrite: bool = False,
    progress: bool = False,
) -> Path:
    """Writes a dlam episode dataset as a local LeRobot dataset (layout ``v2.1``).

    Layout written (``<cam>`` per camera, ``E`` the episode index)::

        meta/info.json             codebase_version "v2.1", fps, chunks_size, path templates,
                                   features, totals, splits; "dlam": the source's cameras,
                                   resolution and render description
        meta/episodes.jsonl        {"episode_index", "tasks": [instruction], "length",
                                    "dlam": {"task", "instruction", "success", "split", "source"}}
        meta/tasks.jsonl           {"task_index", "task"} per distinct instruction
        meta/episodes_stats.jsonl  {"episode_index", "stats": {feature: min/max/mean/std/count}}
        meta/stats.json            the same pooled over all episodes
        data/chunk-000/episode_E.parquet    action, observation.state, timestamp, frame_index,
                                            episode_index, index, task_index (one row a frame)
        videos/chunk-000/observation.images.<cam>/episode_E.mp4

    The LeRobot ``task`` of an episode is its language instruction (its task name when it has
    none); the dlam episode record rides along under ``"dlam"`` so :func:`import_lerobot` gives
    back the task names, instructions and outcomes. Image statistics are per channel in [0, 1].

    Args:
        src (str or PathLike): a finished dlam episode dataset.
        dst (str or PathLike): the LeRobot dataset root to write.

    Keyword Args:
        fps (float, optional): frame rate recorded and encoded; defaults to the dataset's.
        codec (str, optional): one of :data:`EXPORT_CODECS`. Defaults to ``"h264"``.
        overwrite (bool, optional): replace an existing ``dst``. Defaults to ``False``.
        progress (bool, optional): show a tqdm bar. Defaults to ``False``.

    Returns:
        ``dst``. It is written into ``<dst>.incomplete`` and renamed when done.

    Raises:
        KeyError: an unknown codec (the message lists the choices).
        FileExistsError: ``dst`` exists and ``overwrite`` is false.
        ValueError: a yuv420p codec and an odd frame size (use ``h264_lossless``).
    """
    if codec not in EXPORT_CODECS:
        raise KeyError(f"Unknown codec {codec!r}; valid codecs: {sorted(EXPORT_CODECS)}.")
    setting = EXPORT_CODECS[codec]
    dataset = load_dataset(src)
    dst = Path(dst)
    height, width = dataset.resolution
    if setting.pix_fmt == "yuv420p" and (height % 2 or width % 2):
        raise ValueError(
            f"codec {codec!r} (yuv420p) needs even frame sizes; {dataset.path} has "
            f"{height}x{width}: use codec='h264_lossless'."
        )
    if dst.exists() and not overwrite:
        raise FileExistsError(f"{dst} exists; pass overwrite=True to replace it.")
    _pyarrow("writing the data files")
    rate = Fraction(fps if fps is not None else dataset.fps).limit_denominator(1001)
    tmp = incomplete_path(dst)
    shutil.rmtree(tmp, ignore_errors=True)
    try:
        _write_export(dataset, tmp, rate=rate, codec=codec, progress=progress)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    if dst.exists():
        shutil.rmtree(dst)
    tmp.rename(dst)
    return dst


def _episode_columns(
    dataset: EpisodeDataset, record: EpisodeRecord, *, rate: Fraction, task_index: int
) -> dict[str, np.ndarray]:
    """The LeRobot parquet columns of one episode: ``[T, D]`` vectors, ``[T]`` scalars."""
    span, steps = slice(record.start, record.stop), np.arange(record.length)
    columns: dict[str, np.ndarray] = {}
    if dataset.actions is not None:
        columns[_ACTION] = dataset.actions[span].numpy()
    if dataset.states is not None:
        columns[_STATE] = dataset.states[span].numpy()
    columns["timestamp"] = (steps / float(rate)).astype(np.float32)
    columns["frame_index"] = steps
    columns["episode_index"] = np.full(record.length, record.id)
    columns["index"] = steps + record.start
    columns["task_index"] = np.full(record.length, task_index)
    return columns


def _write_parquet(file: Path, columns: dict[str, np.ndarray]) -> None:
    """Writes ``columns`` as one parquet table, vectors as fixed-size float32 lists."""
    import pyarrow as pa

    pq, _ = _pyarrow("writing the data files")
    arrays = {
        name: (
            pa.FixedSizeListArray.from_arrays(pa.array(v.reshape(-1), pa.float32()), v.shape[1])
            if v.ndim == 2
            else pa.array(v)
        )
        for name, v in columns.items()
    }
    file.parent.mkdir(parents=True, exist_ok=True)
    pq.write_table(pa.table(arrays), file)


def _export_features(
    dataset: EpisodeDataset, video_keys: Sequence[str], *, rate: Fraction, setting: _Codec
) -> dict[str, Any]:
    """The ``features`` of ``info.json``: the videos, action, state and the index columns."""
    height, width = dataset.resolution
    video_info = {
        "video.fps": float(rate),
        "video.height": height,
        "video.width": width,
        "video.channels": 3,
        "video.codec": setting.name,
        "video.pix_fmt": setting.pix_fmt,
        "video.is_depth_map": False,
        "has_audio": False,
    }
    features: dict[str, Any] = {
        key: {
            "dtype": "video",
            "shape": [height, width, 3],
            "names": ["height", "width", "channels"],
            "info": dict(video_info),
        }
        for key in video_keys
    }
    if dataset.actions is not None:
        features[_ACTION] = _vector_feature(dataset.actions.shape[1])
    if dataset.states is not None:
        features[_STATE] = _vector_feature(dataset.states.shape[1])
    features["timestamp"] = {"dtype": "float32", "shape": [1], "names": None}
    for name in ("frame_index", "episode_index", "index", "task_index"):
        features[name] = {"dtype": "int64", "shape": [1], "names": None}
    return features


def _write_export(
    dataset: EpisodeDataset, out: Path, *, rate: Fraction, codec: str, progress: bool
) -> None:
    """Writes every file of :func:`export_lerobot` under ``out``."""
    setting = EXPORT_CODECS[codec]
    video_keys = {camera: IMAGE_FEATURE_PREFIX + camera for camera in dataset.cameras}
    tasks: dict[str, int] = {}
    episodes, episodes_stats = [], []
    for record in tqdm(dataset.episodes, desc=f"export {dataset.path.name}", disable=not progress):
        text = record.instruction or record.task
        names = {"episode_chunk": record.id // CHUNKS_SIZE, "episode_index": record.id}
        columns = _episode_columns(
            dataset, record, rate=rate, task_index=tasks.setdefault(text, len(tasks))
        )
        _write_parquet(out / _DATA_PATH.format(**names), columns)
        stats = {name: _feature_stats(v.reshape(len(v), -1)) for name, v in columns.items()}
        for camera, key in video_keys.items():
            frames = dataset.frames(camera)[record.start : record.stop]
            file = out / _VIDEO_PATH.format(video_key=key, **names)
            _write_episode_video(file, frames.permute(0, 2, 3, 1).numpy(), fps=rate, codec=setting)
            stats[key] = _image_stats(frames)
        dlam_record = {
            "task": record.task,
            "instruction": record.instruction,
            "success": record.success,
            "split": record.split,
            "source": record.source,
        }
        episodes.append(
            {
                "episode_index": record.id,
                "tasks": [text],
                "length": record.length,
                "dlam": dlam_record,
            }
        )
        episodes_stats.append({"episode_index": record.id, "stats": stats})

    num_episodes = dataset.num_episodes
    info = {
        "codebase_version": LEROBOT_EXPORT_VERSION,
        "robot_type": None,
        "total_episodes": num_episodes,
        "total_frames": dataset.num_frames,
        "total_tasks": len(tasks),
        "total_videos": num_episodes * len(video_keys),
        "total_chunks": (num_episodes + CHUNKS_SIZE - 1) // CHUNKS_SIZE,
        "chunks_size": CHUNKS_SIZE,
        "fps": int(rate) if rate.denominator == 1 else float(rate),
        "splits": {"train": f"0:{num_episodes}"},
        "data_path": _DATA_PATH,
        "video_path": _VIDEO_PATH,
        "features": _export_features(
            dataset, list(video_keys.values()), rate=rate, setting=setting
        ),
        "dlam": {
            "source": str(dataset.path),
            "cameras": {key: camera for camera, key in video_keys.items()},
            "resolution": list(dataset.resolution),
            "codec": codec,
            "lossless": setting.lossless,
            "render": dataset.metadata.get("render"),
        },
    }
    meta = out / "meta"
    meta.mkdir(parents=True, exist_ok=True)
    (meta / "info.json").write_text(json.dumps(info, indent=4))
    _write_jsonl(meta / "episodes.jsonl", episodes)
    _write_jsonl(meta / "tasks.jsonl", [{"task_index": i, "task": t} for t, i in tasks.items()])
    _write_jsonl(meta / "episodes_stats.jsonl", episodes_stats)
    pooled = {
        name: _merge_stats([e["stats"][name] for e in episodes_stats])
        for name in episodes_stats[0]["stats"]
    }
    (meta / "stats.json").write_text(json.dumps(pooled, indent=4))


# -- command line ------------------------------------------------------------------------------


def _default_resolution(src: Path) -> tuple[int, int]:
    """The frame size of the first video feature of a LeRobot dataset (``[H, W, 3]``)."""
    for feature in _read_info(src).get("features", {}).values():
        if feature.get("dtype") == "video":
            shape = feature["shape"]
            # v2.0 datasets record [3, H, W], later ones [H, W, 3]
            return (shape[1], shape[2]) if shape[0] == 3 else (shape[0], shape[1])
    raise ValueError(f"{src} has no video features.")


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m dlam.data.lerobot export|import SRC DST [options]`` (see the module docstring).

    Returns:
        The exit status (0).
    """
    parser = argparse.ArgumentParser(
        prog="python -m dlam.data.lerobot",
        description="Export a dlam episode dataset to a local LeRobot v2.1 dataset, or import "
        "a local LeRobot dataset (v2.x or v3.x) into a dlam dataset. Nothing is downloaded.",
    )
    commands = parser.add_subparsers(dest="command", required=True)
    export = commands.add_parser("export", help="dlam dataset -> LeRobot v2.1 folder")
    export.add_argument("src", help="a finished dlam episode dataset")
    export.add_argument("dst", help="the LeRobot dataset root to write")
    export.add_argument("--fps", type=float, default=None, help="default: the dataset's")
    export.add_argument("--codec", choices=sorted(EXPORT_CODECS), default="h264")
    export.add_argument("--overwrite", action="store_true")
    imp = commands.add_parser("import", help="LeRobot folder -> dlam dataset")
    imp.add_argument("src", help="the LeRobot dataset root (holding meta/info.json)")
    imp.add_argument("dst", help="the dlam dataset directory to write")
    imp.add_argument(
        "--resolution", type=int, nargs="+", default=None, help="H or H W; default: the video's"
    )
    imp.add_argument("--crop", choices=["center", "none"], default="center")
    imp.add_argument("--heldout-fraction", type=float, default=0.1)
    imp.add_argument("--split-seed", type=int, default=0)
    imp.add_argument("--overwrite", action="store_true")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    if args.command == "export":
        path = export_lerobot(
            args.src,
            args.dst,
            fps=args.fps,
            codec=args.codec,
            overwrite=args.overwrite,
            progress=True,
        )
        print(f"wrote LeRobot {LEROBOT_EXPORT_VERSION} dataset {path}")
        return 0
    resolution = args.resolution or _default_resolution(Path(args.src))
    report = import_lerobot(
        args.src,
        args.dst,
        resolution=tuple(resolution) if len(resolution) == 2 else int(resolution[0]),
        crop=args.crop,
        heldout_fraction=args.heldout_fraction,
        split_seed=args.split_seed,
        overwrite=args.overwrite,
        progress=True,
    )
    print(report.summary())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
