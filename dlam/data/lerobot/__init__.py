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

from collections.abc import Sequence

from dlam.data.lerobot.reader import import_lerobot, lerobot_camera_name
from dlam.data.lerobot.writer import EXPORT_CODECS, LEROBOT_EXPORT_VERSION, export_lerobot

__all__ = [
    "EXPORT_CODECS",
    "LEROBOT_EXPORT_VERSION",
    "export_lerobot",
    "import_lerobot",
    "lerobot_camera_name",
    "main",
]


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m dlam.data.lerobot`` (:func:`dlam.data.lerobot.__main__.main`)."""
    from dlam.data.lerobot.__main__ import main as cli

    return cli(argv)
