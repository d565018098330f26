"""Decoding video files into fixed-size uint8 frames (PyAV): crop, resize, frame-rate drop."""

from __future__ import annotations

import logging
import os
from dataclasses import dataclass

import numpy as np
import torch
import torch.nn.functional as F

from dlam.data.format import normalize_resolution

__all__ = [
    "CROPS",
    "VIDEO_EXTENSIONS",
    "DecodedVideo",
    "VideoDecodeError",
    "read_video",
    "resize_frames",
]

logger = logging.getLogger(__name__)

#: File extensions the video-folder importer picks up.
VIDEO_EXTENSIONS = (".mp4", ".webm", ".gif", ".mov", ".mkv", ".avi")
#: Crop modes before resizing: ``"center"`` crops the largest centred square (for square
#: resolutions; in general the centred box of the target aspect ratio), ``"none"`` stretches.
CROPS = ("center", "none")
# Frames decoded before they are resized together.
_CHUNK = 64


class VideoDecodeError(RuntimeError):
    """A video file could not be opened or decoded (the message names the file)."""


@dataclass(frozen=True)
class DecodedVideo:
    """Frames of one video.

    Attributes:
        frames (torch.Tensor): uint8 ``[T, 3, H, W]``.
        fps (float | None): frame rate of the returned frames (``None`` if the file has none).
        source_size (tuple of int): ``(height, width)`` of the frames in the file.
    """

    frames: torch.Tensor
    fps: float | None
    source_size: tuple[int, int]


def resize_frames(
    frames: torch.Tensor | np.ndarray, resolution: int | tuple[int, int], *, crop: str = "center"
) -> torch.Tensor:
    """Crops and resizes channels-last frames.

    Args:
        frames (uint8 tensor or array): ``[T, h, w, 3]``.
        resolution (int or (int, int)): output ``H`` or ``(H, W)``.

    Keyword Args:
        crop (str, optional): one of :data:`CROPS`. Defaults to ``"center"``.

    Returns:
        uint8 ``[T, 3, H, W]`` (antialiased bilinear resize).
    """
    if crop not in CROPS:
        raise ValueError(f"Unknown crop {crop!r}; valid crops: {list(CROPS)}.")
    height, width = normalize_resolution(resolution)
    frames = torch.as_tensor(frames)
    if frames.ndim != 4 or frames.shape[-1] != 3:
        raise ValueError(f"frames must have shape [T, h, w, 3], got {list(frames.shape)}.")
    frames = frames.permute(0, 3, 1, 2)
    if crop == "center":
        src_h, src_w = frames.shape[-2:]
        box_h, box_w = min(src_h, src_w * height // width), min(src_w, src_h * width // height)
        top, left = (src_h - box_h) // 2, (src_w - box_w) // 2
        frames = frames[..., top : top + box_h, left : left + box_w]
    if tuple(frames.shape[-2:]) == (height, width):
        return frames.contiguous()
    resized = F.interpolate(
        frames.float(), size=(height, width), mode="bilinear", antialias=True, align_corners=False
    )
    return resized.round_().clamp_(0, 255).to(torch.uint8)


def read_video(
    path: str | os.PathLike,
    *,
    resolution: int | tuple[int, int],
    crop: str = "center",
    fps: float | None = None,
    start_time: float | None = None,
    end_time: float | None = None,
) -> DecodedVideo:
    """Decodes the first video stream of a file into resized frames.

    Args:
        path (str or PathLike): the video file (anything FFmpeg reads: mp4, webm, gif, ...).

    Keyword Args:
        resolution (int or (int, int)): output ``H`` or ``(H, W)``.
        crop (str, optional): one of :data:`CROPS`. Defaults to ``"center"``.
        fps (float, optional): drop frames to at most this rate; by default keep every frame.
        start_time (float, optional): first timestamp to keep, in seconds.
        end_time (float, optional): keep frames strictly before this timestamp, in seconds.

    Returns:
        A :class:`DecodedVideo`.

    Raises:
        VideoDecodeError: the file cannot be opened, has no video stream, fails to decode, or
            yields no frame.
    """
    if crop not in CROPS:
        raise ValueError(f"Unknown crop {crop!r}; valid crops: {list(CROPS)}.")
    import av  # imported here: datasets and samplers load without PyAV

    chunks: list[torch.Tensor] = []
    pending: list[np.ndarray] = []
    try:
        with av.open(str(path)) as container:
            if not container.streams.video:
                raise VideoDecodeError(f"{path}: no video stream.")
            stream = container.streams.video[0]
            stream.thread_type = "AUTO"
            rate = stream.average_rate or stream.guessed_rate
            source_fps = float(rate) if rate else None
            if start_time and stream.time_base is not None:
                container.seek(int(start_time / stream.time_base), stream=stream, backward=True)
            keep_every = None if fps is None or source_fps is None else 1.0 / fps
            next_time = start_time or 0.0
            source_size = (stream.height, stream.width)
            for position, frame in enumerate(container.decode(stream)):
                time = frame.time
                if time is None:
                    time = position / source_fps if source_fps else float(position)
                if start_time is not None and time < start_time - 1e-6:
                    continue
                if end_time is not None and time >= end_time - 1e-6:
                    break
                if keep_every is not None:
                    if time + 0.5 / source_fps < next_time:
                        continue
                    while next_time <= time + 0.5 / source_fps:
                        next_time += keep_every
                pending.append(frame.to_ndarray(format="rgb24"))
                if len(pending) == _CHUNK:
                    chunks.append(resize_frames(np.stack(pending), resolution, crop=crop))
                    pending.clear()
    except VideoDecodeError:
        raise
    except (av.FFmpegError, OSError, ValueError) as err:
        raise VideoDecodeError(f"{path}: cannot decode: {err}") from err
    if pending:
        chunks.append(resize_frames(np.stack(pending), resolution, crop=crop))
    if not chunks:
        raise VideoDecodeError(f"{path}: no frames decoded.")
    out_fps = source_fps if keep_every is None else min(fps, source_fps)
    return DecodedVideo(torch.cat(chunks), out_fps, source_size)
