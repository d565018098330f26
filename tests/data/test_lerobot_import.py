"""import_lerobot on tiny fake LeRobot v2 (and, with pyarrow, v3) folders."""

from __future__ import annotations

import json
import sys

import numpy as np
import pytest
import torch
from datagen import gray_ramp, write_video

from dlam.data import import_lerobot
from dlam.data.lerobot import lerobot_camera_name

FPS = 20
LENGTHS = [10, 8, 12]
TOP, WRIST = "observation.images.top", "observation.images.wrist"


def _features():
    return {
        TOP: {"dtype": "video", "shape": [32, 48, 3]},
        WRIST: {"dtype": "video", "shape": [24, 24, 3]},
        "action": {"dtype": "float32", "shape": [2]},
        "observation.state": {"dtype": "float32", "shape": [3]},
        "frame_index": {"dtype": "int64", "shape": [1]},
        "episode_index": {"dtype": "int64", "shape": [1]},
    }


def _table(episode: int, length: int, first: int):
    pa = pytest.importorskip("pyarrow")
    steps = np.arange(length)
    return pa.table(
        {
            "action": [[float(first + t), 1.0] for t in steps],
            "observation.state": [[float(t)] * 3 for t in steps],
            "frame_index": steps,
            "episode_index": np.full(length, episode),
        }
    )


def _write_json(path, content, lines=False):
    path.parent.mkdir(parents=True, exist_ok=True)
    if lines:
        path.write_text("".join(json.dumps(row) + "\n" for row in content))
    else:
        path.write_text(json.dumps(content))


def make_v2(root, *, parquet: bool, corrupt_episode: int | None = None):
    info = {
        "codebase_version": "v2.1",
        "fps": FPS,
        "chunks_size": 1000,
        "total_episodes": len(LENGTHS),
        "data_path": "data/chunk-{episode_chunk:03d}/episode_{episode_index:06d}.parquet",
        "video_path": (
            "videos/chunk-{episode_chunk:03d}/{video_key}/episode_{episode_index:06d}.mp4"
        ),
        "features": _features(),
    }
    _write_json(root / "meta" / "info.json", info)
    episodes = [
        {"episode_index": i, "tasks": [f"task {i % 2}"], "length": n} for i, n in enumerate(LENGTHS)
    ]
    _write_json(root / "meta" / "episodes.jsonl", episodes, lines=True)
    first = 0
    for episode, length in enumerate(LENGTHS):
        for key, (height, width) in ((TOP, (32, 48)), (WRIST, (24, 24))):
            file = root / f"videos/chunk-000/{key}/episode_{episode:06d}.mp4"
            file.parent.mkdir(parents=True, exist_ok=True)
            if episode == corrupt_episode and key == WRIST:
                file.write_bytes(b"truncated")
            else:
                write_video(file, gray_ramp(length, height, width), fps=FPS)
        if parquet:
            import pyarrow.parquet as pq

            file = root / f"data/chunk-000/episode_{episode:06d}.parquet"
            file.parent.mkdir(parents=True, exist_ok=True)
            pq.write_table(_table(episode, length, first), file)
        first += length
    return root


def _hide_pyarrow(monkeypatch):
    for name in ("pyarrow", "pyarrow.parquet", "pyarrow.compute"):
        monkeypatch.setitem(sys.modules, name, None)


class TestLeRobotV2:
    def test_frames_only_without_pyarrow(self, tmp_path, monkeypatch, caplog):
        _hide_pyarrow(monkeypatch)
        src = make_v2(tmp_path / "lr", parquet=False, corrupt_episode=1)
        report = import_lerobot(src, tmp_path / "ds", resolution=16)
        assert "pip install pyarrow" in caplog.text
        assert report.imported == 2 and report.skipped[0][0] == "episode_000001"
        dataset = report.dataset
        assert dataset.cameras == ("top", "wrist") and dataset.fps == FPS
        assert not dataset.has_actions
        assert [e.length for e in dataset.episodes] == [10, 12]
        assert [e.task for e in dataset.episodes] == ["task 0", "task 0"]
        assert dataset.frames("wrist").shape == (22, 3, 16, 16)

    def test_actions_need_pyarrow(self, tmp_path, monkeypatch):
        _hide_pyarrow(monkeypatch)
        src = make_v2(tmp_path / "lr", parquet=False)
        with pytest.raises(ImportError, match="pip install pyarrow"):
            import_lerobot(src, tmp_path / "ds", resolution=16, with_actions=True)

    def test_with_parquet(self, tmp_path):
        pytest.importorskip("pyarrow")
        src = make_v2(tmp_path / "lr", parquet=True)
        dataset = import_lerobot(src, tmp_path / "ds", resolution=16, video_keys=[TOP]).dataset
        assert dataset.cameras == ("top",)
        assert torch.equal(dataset.actions[:, 0], torch.arange(sum(LENGTHS)).float())
        assert dataset.states.shape == (sum(LENGTHS), 3)
        assert dataset.episodes[1].instruction == "task 1"

    def test_bad_input(self, tmp_path):
        with pytest.raises(FileNotFoundError, match="info.json"):
            import_lerobot(tmp_path, tmp_path / "ds", resolution=16)
        src = make_v2(tmp_path / "lr", parquet=False)
        with pytest.raises(KeyError, match="available"):
            import_lerobot(src, tmp_path / "ds", resolution=16, video_keys=["observation.top"])

    def test_camera_names(self):
        assert lerobot_camera_name("observation.images.cam_high") == "cam_high"
        assert lerobot_camera_name("observation.images.left wrist") == "left_wrist"


class TestLeRobotV3:
    def test_concatenated_videos(self, tmp_path):
        pq = pytest.importorskip("pyarrow.parquet")
        pa = pytest.importorskip("pyarrow")
        root = tmp_path / "lr3"
        info = {
            "codebase_version": "v3.0",
            "fps": FPS,
            "data_path": "data/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet",
            "video_path": "videos/{video_key}/chunk-{chunk_index:03d}/file-{file_index:03d}.mp4",
            "features": {k: v for k, v in _features().items() if k != WRIST},
        }
        _write_json(root / "meta" / "info.json", info)
        lengths = LENGTHS[:2]
        video = root / f"videos/{TOP}/chunk-000/file-000.mp4"
        video.parent.mkdir(parents=True)
        write_video(video, gray_ramp(sum(lengths), 32, 48), fps=FPS)
        bounds = np.cumsum([0, *lengths]) / FPS
        episodes = pa.table(
            {
                "episode_index": [0, 1],
                "tasks": [["push"], ["pull"]],
                "length": lengths,
                "data/chunk_index": [0, 0],
                "data/file_index": [0, 0],
                f"videos/{TOP}/chunk_index": [0, 0],
                f"videos/{TOP}/file_index": [0, 0],
                f"videos/{TOP}/from_timestamp": bounds[:-1],
                f"videos/{TOP}/to_timestamp": bounds[1:],
            }
        )
        (root / "meta/episodes/chunk-000").mkdir(parents=True)
        pq.write_table(episodes, root / "meta/episodes/chunk-000/file-000.parquet")
        (root / "data/chunk-000").mkdir(parents=True)
        data = pa.concat_tables([_table(0, lengths[0], 0), _table(1, lengths[1], lengths[0])])
        pq.write_table(data, root / "data/chunk-000/file-000.parquet")
        dataset = import_lerobot(root, tmp_path / "ds", resolution=16).dataset
        assert [e.length for e in dataset.episodes] == lengths
        assert [e.task for e in dataset.episodes] == ["push", "pull"]
        gray = dataset.frames("top").float().mean(dim=(1, 2, 3))
        assert torch.allclose(gray, torch.arange(sum(lengths)) * 10.0, atol=4)
        assert torch.equal(dataset.actions[:, 0], torch.arange(sum(lengths)).float())
