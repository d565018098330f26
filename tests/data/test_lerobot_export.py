"""export_lerobot → import_lerobot round trips, the written LeRobot v2.1 layout and the CLI."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch

from dlam.data import EpisodeDatasetWriter, export_lerobot, import_lerobot, load_dataset
from dlam.data.lerobot import LEROBOT_EXPORT_VERSION, main, writer

pq = pytest.importorskip("pyarrow.parquet", reason="LeRobot parquet files need pyarrow")

RES = 16
FPS = 10
CAMERAS = ("corner2", "gripperPOV")
LENGTHS = (5, 7, 4)
TASKS = ("reach", "push", "reach")
INSTRUCTIONS = ("reach the goal", "push the puck", None)


def smooth_frames(length: int, camera: int, seed: int) -> torch.Tensor:
    """uint8 ``[T, 3, RES, RES]``: a per-episode colour plus a horizontal ramp moving with t
    (smooth, so a lossy codec stays close)."""
    g = torch.Generator().manual_seed(seed)
    colour = torch.randint(40, 200, (3,), generator=g).float()
    x = torch.arange(RES).float()
    t = torch.arange(length).float()
    ramp = 3.0 * (x[None, :] + 2 * t[:, None])  # [T, W]
    frames = colour[None, :, None, None] + ramp[:, None, None, :] + 10.0 * camera
    return frames.expand(length, 3, RES, RES).clamp(0, 255).to(torch.uint8).contiguous()


@pytest.fixture
def dataset(tmp_path):
    g = torch.Generator().manual_seed(0)
    path = tmp_path / "dlam"
    with EpisodeDatasetWriter(
        path, cameras=list(CAMERAS), resolution=RES, fps=FPS, heldout_fraction=0.0
    ) as writer:
        for i, (length, task, text) in enumerate(zip(LENGTHS, TASKS, INSTRUCTIONS, strict=True)):
            writer.add_episode(
                {c: smooth_frames(length, k, seed=i) for k, c in enumerate(CAMERAS)},
                task=task,
                actions=torch.randn(length, 4, generator=g),
                states=torch.randn(length, 3, generator=g),
                success=i != 1,
                instruction=text,
                source=f"rollout{i}",
            )
    return load_dataset(path)


def _import(src, dst):
    return import_lerobot(src, dst, resolution=RES, heldout_fraction=0.0).dataset


def _assert_same_episodes(a, b) -> None:
    assert b.cameras == a.cameras and b.fps == a.fps and b.resolution == a.resolution
    for x, y in zip(a.episodes, b.episodes, strict=True):
        assert (y.start, y.length, y.task, y.instruction, y.success, y.split) == (
            x.start,
            x.length,
            x.task,
            x.instruction,
            x.success,
            x.split,
        )
    assert torch.equal(b.actions, a.actions) and torch.equal(b.states, a.states)
    assert torch.equal(b.data["step"], a.data["step"])
    assert torch.equal(b.data["episode"], a.data["episode"])


class TestExportLeRobot:
    def test_lossless_round_trip_is_exact(self, dataset, tmp_path):
        out = export_lerobot(dataset.path, tmp_path / "lr", codec="h264_lossless")
        back = _import(out, tmp_path / "back")
        _assert_same_episodes(dataset, back)
        for camera in CAMERAS:
            assert torch.equal(back.frames(camera), dataset.frames(camera))

    @pytest.mark.parametrize("codec", ["h264", "av1"])
    def test_lossy_round_trip_within_codec_tolerance(self, dataset, tmp_path, codec):
        out = export_lerobot(dataset.path, tmp_path / "lr", codec=codec)  # yuv420p
        back = _import(out, tmp_path / "back")
        _assert_same_episodes(dataset, back)
        for camera in CAMERAS:
            error = (back.frames(camera).float() - dataset.frames(camera).float()).abs()
            assert error.mean() < 3.0 and error.max() <= 16

    def test_layout(self, dataset, tmp_path):
        out = export_lerobot(dataset.path, tmp_path / "lr", fps=20)
        info = json.loads((out / "meta/info.json").read_text())
        assert info["codebase_version"] == LEROBOT_EXPORT_VERSION == "v2.1"
        assert info["fps"] == 20 and info["chunks_size"] == 1000
        assert (info["total_episodes"], info["total_frames"]) == (3, sum(LENGTHS))
        assert info["total_videos"] == 6 and info["total_tasks"] == 3
        top = info["features"]["observation.images.corner2"]
        assert top["dtype"] == "video" and top["shape"] == [RES, RES, 3]
        assert top["info"]["video.codec"] == "h264"
        assert info["features"]["action"]["shape"] == [4]
        assert info["features"]["observation.state"]["shape"] == [3]
        rows = [json.loads(line) for line in (out / "meta/episodes.jsonl").read_text().splitlines()]
        assert [r["length"] for r in rows] == list(LENGTHS)
        assert [r["tasks"] for r in rows] == [["reach the goal"], ["push the puck"], ["reach"]]
        tasks = [json.loads(line) for line in (out / "meta/tasks.jsonl").read_text().splitlines()]
        assert [t["task"] for t in tasks] == ["reach the goal", "push the puck", "reach"]
        # episode 1: global frames 5..11, its own rows; task index 1; timestamps at 20 fps
        table = pq.read_table(out / "data/chunk-000/episode_000001.parquet").to_pydict()
        assert table["index"] == list(range(5, 12)) and table["frame_index"] == list(range(7))
        assert table["task_index"] == [1] * 7 and table["episode_index"] == [1] * 7
        np.testing.assert_allclose(table["timestamp"], np.arange(7) / 20, atol=1e-6)
        np.testing.assert_array_equal(np.array(table["action"]), dataset.actions[5:12].numpy())
        for camera in CAMERAS:
            for e in range(3):
                assert (
                    out / f"videos/chunk-000/observation.images.{camera}/episode_{e:06d}.mp4"
                ).is_file()
        # pooled statistics: the mean and std over all frames, computed independently
        stats = json.loads((out / "meta/stats.json").read_text())
        actions = dataset.actions.double()
        np.testing.assert_allclose(stats["action"]["mean"], actions.mean(0), atol=1e-6)
        np.testing.assert_allclose(stats["action"]["std"], actions.std(0, correction=0), atol=1e-6)
        assert stats["action"]["count"] == [sum(LENGTHS)]
        pixels = dataset.frames("corner2").double() / 255
        np.testing.assert_allclose(
            np.array(stats["observation.images.corner2"]["mean"]).reshape(3),
            pixels.mean(dim=(0, 2, 3)),
            atol=1e-6,
        )
        per_episode = (out / "meta/episodes_stats.jsonl").read_text().splitlines()
        assert len(per_episode) == 3

    def test_frames_only_and_odd_sizes(self, tmp_path):
        path = tmp_path / "odd"
        frames = torch.randint(0, 256, (4, 3, 15, 15), generator=torch.Generator().manual_seed(0))
        with EpisodeDatasetWriter(path, cameras=["top"], resolution=15, fps=FPS) as writer:
            writer.add_episode({"top": frames.to(torch.uint8)}, task="look")
        with pytest.raises(ValueError, match="even frame sizes.*h264_lossless"):
            export_lerobot(path, tmp_path / "lr")
        out = export_lerobot(path, tmp_path / "lr", codec="h264_lossless")
        info = json.loads((out / "meta/info.json").read_text())
        assert "action" not in info["features"] and "observation.state" not in info["features"]
        back = import_lerobot(out, tmp_path / "back", resolution=15).dataset
        assert not back.has_actions and back.episodes[0].task == "look"
        assert back.episodes[0].instruction is None
        assert torch.equal(back.frames("top"), frames.to(torch.uint8))

    def test_failed_export_leaves_nothing(self, dataset, tmp_path, monkeypatch):
        def fail(*args, **kwargs):
            raise OSError("disk full")

        monkeypatch.setattr(writer, "_write_episode_video", fail)
        with pytest.raises(OSError, match="disk full"):
            export_lerobot(dataset.path, tmp_path / "lr")
        assert sorted(p.name for p in tmp_path.iterdir()) == ["dlam"]

    def test_refusals(self, dataset, tmp_path):
        with pytest.raises(KeyError, match="h264_lossless"):
            export_lerobot(dataset.path, tmp_path / "lr", codec="vp9")
        (tmp_path / "taken").mkdir()
        with pytest.raises(FileExistsError, match="overwrite"):
            export_lerobot(dataset.path, tmp_path / "taken")
        assert not (tmp_path / "lr").exists()

    def test_cli_round_trip(self, dataset, tmp_path, capsys):
        out = tmp_path / "lr"
        assert main(["export", str(dataset.path), str(out), "--codec", "h264_lossless"]) == 0
        assert main(["import", str(out), str(tmp_path / "back"), "--heldout-fraction", "0"]) == 0
        assert "imported 3 episodes" in capsys.readouterr().out
        back = load_dataset(tmp_path / "back")
        _assert_same_episodes(dataset, back)
        assert torch.equal(back.frames("gripperPOV"), dataset.frames("gripperPOV"))
