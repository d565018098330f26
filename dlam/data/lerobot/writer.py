"""Export a dlam dataset as a local LeRobot ``v2.1`` dataset (:func:`export_lerobot`).

Layout and command line: :mod:`dlam.data.lerobot`.
"""

from __future__ import annotations

import json
import logging
import os
import shutil
from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np
import torch
from tqdm.auto import tqdm

from dlam.data.dataset import EpisodeDataset, load_dataset
from dlam.data.format import EpisodeRecord, incomplete_path
from dlam.data.lerobot.reader import _ACTION, _STATE, _pyarrow

__all__ = ["EXPORT_CODECS", "LEROBOT_EXPORT_VERSION", "export_lerobot"]

logger = logging.getLogger(__name__)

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
