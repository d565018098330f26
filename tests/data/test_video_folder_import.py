"""read_video / resize_frames / import_video_folder on videos written by the test."""

from __future__ import annotations

import logging

import imageio.v3 as iio
import numpy as np
import pytest
import torch
from datagen import gray_ramp, write_video

from dlam.data import (
    VideoDecodeError,
    import_video_folder,
    incomplete_path,
    load_dataset,
    read_video,
    resize_frames,
)


@pytest.fixture
def videos(tmp_path):
    src = tmp_path / "videos"
    (src / "pick").mkdir(parents=True)
    write_video(src / "a.mp4", gray_ramp(12, 48, 80))  # not square: centre-cropped
    write_video(src / "pick" / "b.mp4", gray_ramp(20, 64, 64), fps=40)  # dropped to 20 fps
    iio.imwrite(src / "c.gif", gray_ramp(6, 24, 24, step=40), duration=50, loop=0)
    (src / "broken.mp4").write_bytes(b"\x00not a video" * 50)
    (src / "notes.txt").write_text("ignored")
    return src


class TestReadVideo:
    def test_mp4_and_gif(self, videos):
        video = read_video(videos / "a.mp4", resolution=16)
        assert video.frames.shape == (12, 3, 16, 16) and video.frames.dtype == torch.uint8
        assert video.fps == 20 and video.source_size == (48, 80)
        gray = video.frames.float().mean(dim=(1, 2, 3))
        assert torch.allclose(gray, torch.arange(12) * 10.0, atol=4)  # lossy codec
        gif = read_video(videos / "c.gif", resolution=(8, 12), crop="none")
        assert gif.frames.shape == (6, 3, 8, 12) and gif.fps == pytest.approx(20)
        assert torch.equal(gif.frames[:, 0, 0, 0], torch.arange(6, dtype=torch.uint8) * 40)

    def test_frame_rate_drop(self, videos):
        video = read_video(videos / "pick" / "b.mp4", resolution=8, fps=20)
        assert video.frames.shape[0] == 10 and video.fps == 20
        gray = video.frames.float().mean(dim=(1, 2, 3))
        assert torch.allclose(gray, torch.arange(10) * 20.0, atol=4)

    def test_corrupt_file(self, videos, tmp_path):
        with pytest.raises(VideoDecodeError, match="broken.mp4"):
            read_video(videos / "broken.mp4", resolution=8)
        with pytest.raises(VideoDecodeError, match="missing.mp4"):
            read_video(tmp_path / "missing.mp4", resolution=8)


class TestResizeFrames:
    def test_center_crop(self):
        frames = np.zeros((2, 20, 40, 3), np.uint8)
        frames[:, :, 10:30] = 200  # the centred 20x20 square
        assert (resize_frames(frames, 10) == 200).all()
        stretched = resize_frames(frames, 10, crop="none")
        assert stretched.shape == (2, 3, 10, 10) and (stretched[..., 0] < 100).all()
        with pytest.raises(ValueError, match="valid crops"):
            resize_frames(frames, 10, crop="left")


class TestImportVideoFolder:
    def test_import_with_corrupt_file(self, videos, tmp_path, caplog):
        with caplog.at_level(logging.WARNING):
            report = import_video_folder(videos, tmp_path / "ds", resolution=16)
        assert report.imported == 3 and [s for s, _ in report.skipped] == ["broken.mp4"]
        assert "skipped 1 inputs" in caplog.text and "broken.mp4" in caplog.text
        dataset = report.dataset
        assert dataset.cameras == ("video",) and dataset.fps == 20
        assert {e.source: e.length for e in dataset.episodes} == {
            "a.mp4": 12,
            "c.gif": 6,
            "pick/b.mp4": 10,
        }
        assert {e.source: e.task for e in dataset.episodes}["pick/b.mp4"] == "pick"
        assert dataset.metadata["info"]["skipped"][0][0] == "broken.mp4"
        assert dataset.frames("video").shape == (28, 3, 16, 16)

    def test_resume(self, videos, tmp_path, monkeypatch):
        import dlam.data.video_folder as module

        calls = []

        def failing(path, **kwargs):
            calls.append(path.name)
            if len(calls) == 3:
                raise KeyboardInterrupt
            return read_video(path, **kwargs)

        monkeypatch.setattr(module, "read_video", failing)
        with pytest.raises(KeyboardInterrupt):
            import_video_folder(videos, tmp_path / "ds", resolution=8)
        assert incomplete_path(tmp_path / "ds").exists()
        monkeypatch.setattr(module, "read_video", read_video)
        report = import_video_folder(videos, tmp_path / "ds", resolution=8, resume=True)
        assert report.resumed == 1 and report.imported == 2
        assert load_dataset(tmp_path / "ds").num_episodes == 3

    def test_nothing_readable(self, tmp_path):
        (tmp_path / "bad").mkdir()
        (tmp_path / "bad" / "x.mp4").write_bytes(b"junk")
        with pytest.raises(ValueError, match="all 1 inputs were skipped.*x.mp4"):
            import_video_folder(tmp_path / "bad", tmp_path / "ds", resolution=8)
        with pytest.raises(FileNotFoundError, match="No video files"):
            import_video_folder(tmp_path, tmp_path / "ds2", resolution=8, extensions=(".webm",))
        with pytest.raises(NotADirectoryError):
            import_video_folder(tmp_path / "nope", tmp_path / "ds3", resolution=8)
