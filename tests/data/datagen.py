"""Builders of small datasets whose pixels encode where each frame came from, and test videos.

Frame ``g`` (global index) of camera ``c`` holds ``g % 256`` in channel 0, ``g // 256`` in
channel 1 and ``c`` in channel 2 (every pixel); its action is ``[g, 1]`` and its state ``[g]``.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import av
import numpy as np
import torch

from dlam.data import EpisodeDatasetWriter

RES = 8
CAMERAS = ("corner2", "gripperPOV")


def coded_frames(first: int, length: int, camera: int, res: int = RES) -> torch.Tensor:
    """Frames ``first .. first + length - 1`` of camera ``camera``, uint8 ``[T, 3, res, res]``."""
    g = torch.arange(first, first + length)
    code = torch.stack([g % 256, g // 256, torch.full_like(g, camera)], dim=1).to(torch.uint8)
    return code[:, :, None, None].expand(length, 3, res, res).contiguous()


def decode_index(pixels: torch.Tensor) -> torch.Tensor:
    """Global frame index from coded pixels ``[..., 3, H, W]``."""
    return pixels[..., 0, 0, 0].long() + 256 * pixels[..., 1, 0, 0].long()


def decode_camera(pixels: torch.Tensor) -> torch.Tensor:
    """Camera index from coded pixels ``[..., 3, H, W]``."""
    return pixels[..., 2, 0, 0].long()


def write_coded_episodes(
    writer: EpisodeDatasetWriter, lengths: Sequence[int], tasks: Sequence[str], actions: bool
) -> None:
    first = writer.num_frames
    for length, task in zip(lengths, tasks, strict=True):
        frames = {c: coded_frames(first, length, i) for i, c in enumerate(writer.cameras)}
        g = torch.arange(first, first + length, dtype=torch.float32)
        writer.add_episode(
            frames,
            task=task,
            actions=torch.stack([g, torch.ones_like(g)], 1) if actions else None,
            states=g[:, None] if actions else None,
            success=length % 2 == 0,
            instruction=f"do {task}",
            source=f"{task}/{first}",
        )
        first += length


def write_video(path: Path, frames: np.ndarray, fps: int = 20) -> Path:
    """Writes uint8 ``[T, H, W, 3]`` frames as an H.264 mp4 (PyAV)."""
    with av.open(str(path), "w") as container:
        stream = container.add_stream("libx264", rate=fps)
        stream.height, stream.width = frames.shape[1:3]
        stream.pix_fmt = "yuv420p"
        for frame in frames:
            for packet in stream.encode(av.VideoFrame.from_ndarray(frame, format="rgb24")):
                container.mux(packet)
        for packet in stream.encode():
            container.mux(packet)
    return path


def gray_ramp(length: int, height: int, width: int, step: int = 10) -> np.ndarray:
    """Frames of uniform gray ``step * t``, uint8 ``[T, H, W, 3]``."""
    values = (np.arange(length) * step % 256).astype(np.uint8)
    return np.broadcast_to(values[:, None, None, None], (length, height, width, 3)).copy()
