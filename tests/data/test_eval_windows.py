"""sample_eval_windows: held-out only, spacing, action sums, determinism."""

from __future__ import annotations

import logging

import pytest
import torch
from datagen import decode_camera, decode_index

from dlam.data import sample_eval_windows
from dlam.keys import INDEX_KEY

LENGTHS = [60, 25, 41, 70, 33, 52, 64, 48]


class TestEvalWindows:
    def test_windows_come_from_heldout_episodes(self, make_dataset):
        dataset = make_dataset(LENGTHS, heldout_fraction=0.25)
        heldout = set(dataset.split("heldout").tolist())
        windows = sample_eval_windows(
            dataset, gap=4, num_segments=5, num_windows=40, camera="gripperPOV", seed=0
        )
        assert windows["pixels"].shape == (40, 6, 3, 8, 8)
        assert set(windows["episode"].tolist()) <= heldout
        frames = decode_index(windows["pixels"])  # [W, n + 1]
        starts = dataset.starts[windows["episode"]]
        assert torch.equal(frames[:, 0], starts + windows[INDEX_KEY])
        assert (frames.diff(dim=1) == 4).all()
        assert (windows[INDEX_KEY] + 20 < dataset.lengths[windows["episode"]]).all()
        assert (decode_camera(windows["pixels"]) == 1).all()
        assert (windows["gap"] == 4).all()
        assert len(set(frames[:, 0].tolist())) == 40  # distinct windows

    def test_split_none_draws_from_every_episode(self, make_dataset):
        dataset = make_dataset(LENGTHS, heldout_fraction=0.25)
        kwargs = {"gap": 4, "num_segments": 5, "num_windows": 10_000, "camera": "corner2"}
        every = sample_eval_windows(dataset, split=None, **kwargs)
        # all valid starts of all episodes: an episode of T frames has T - 20 windows of 21 frames
        assert every.batch_size[0] == sum(n - 20 for n in LENGTHS)
        assert set(every["episode"].tolist()) == set(range(len(LENGTHS)))
        heldout = sample_eval_windows(dataset, split="heldout", **kwargs)
        train = sample_eval_windows(dataset, split="train", **kwargs)
        assert heldout.batch_size[0] + train.batch_size[0] == every.batch_size[0]

    def test_action_sum(self, make_dataset):
        dataset = make_dataset(LENGTHS)
        windows = sample_eval_windows(
            dataset, gap=3, num_segments=4, num_windows=10, camera="corner2", seed=1
        )
        first = decode_index(windows["pixels"][:, 0]).float()  # [W]
        # action t = [t, 1]: a segment from frame s sums s + (s + 1) + (s + 2) and 1 + 1 + 1.
        segment_start = first[:, None] + 3 * torch.arange(4)
        expected = torch.stack([3 * segment_start + 3, torch.full_like(segment_start, 3)], -1)
        assert torch.equal(windows["action_sum"], expected)

    def test_deterministic(self, make_dataset):
        dataset = make_dataset(LENGTHS)
        kwargs = {"gap": 2, "num_segments": 10, "num_windows": 8, "camera": "corner2"}
        one = sample_eval_windows(dataset, seed=3, **kwargs)
        assert (one == sample_eval_windows(dataset, seed=3, **kwargs)).all()
        other = sample_eval_windows(dataset, seed=4, **kwargs)
        assert not torch.equal(one[INDEX_KEY], other[INDEX_KEY])

    def test_few_windows_and_errors(self, make_dataset, caplog):
        dataset = make_dataset(LENGTHS, actions=False)
        with caplog.at_level(logging.WARNING, logger="dlam.data.samplers"):
            windows = sample_eval_windows(
                dataset, gap=5, num_segments=10, num_windows=10_000, camera="corner2"
            )
        assert "returning all of them" in caplog.text
        assert "action_sum" not in windows.keys() and 0 < len(windows) < 10_000
        with pytest.raises(ValueError, match="no episode"):
            sample_eval_windows(dataset, gap=10, num_segments=10, num_windows=1, camera="corner2")
        with pytest.raises(KeyError, match="available"):
            sample_eval_windows(dataset, gap=1, num_segments=1, num_windows=1, camera="top")
