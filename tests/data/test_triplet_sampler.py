"""TripletSampler: exact gaps, episode boundaries, splits, cameras, seeding."""

from __future__ import annotations

import logging

import pytest
import torch
from datagen import decode_camera, decode_index

from dlam.data import TripletSampler, benchmark_sampling
from dlam.keys import INDEX_KEY

LENGTHS = [30, 21, 12, 45, 25, 33, 22, 40]


def _check_batch(dataset, batch, split="train"):
    episode, index, gap = batch["episode"], batch[INDEX_KEY], batch["gap"]
    frames = decode_index(batch["pixels"])  # [B, 3] global frame indices
    starts, lengths = dataset.starts[episode], dataset.lengths[episode]
    assert torch.equal(frames[:, 0], starts + index)
    assert torch.equal(frames[:, 1] - frames[:, 0], gap)
    assert torch.equal(frames[:, 2] - frames[:, 1], gap)
    assert (index >= 0).all() and (index + 2 * gap < lengths).all()
    assert set(episode.tolist()) <= set(dataset.split(split).tolist())


class TestTripletSampler:
    def test_frames_are_k_apart_inside_train_episodes(self, make_dataset):
        dataset = make_dataset(LENGTHS)
        sampler = TripletSampler(dataset, batch_size=64, gaps=5, cameras="corner2", seed=0)
        for _ in range(20):
            batch = sampler.sample()
            assert batch["pixels"].shape == (64, 3, 3, 8, 8)
            assert batch["pixels"].dtype == torch.uint8
            assert "view" not in batch.keys()
            _check_batch(dataset, batch)

    def test_gap_set_and_cameras(self, make_dataset):
        dataset = make_dataset(LENGTHS)
        sampler = TripletSampler(dataset, batch_size=256, gaps=(2, 5, 10), seed=1)
        batch = sampler.sample()
        _check_batch(dataset, batch)
        assert set(batch["gap"].tolist()) == {2, 5, 10}
        assert set(batch["view"].tolist()) == {0, 1}
        assert (decode_camera(batch["pixels"]) == batch["view"][:, None]).all()

    def test_heldout_split_and_all(self, make_dataset):
        dataset = make_dataset(LENGTHS)
        batch = TripletSampler(dataset, batch_size=128, gaps=3, split="heldout").sample()
        _check_batch(dataset, batch, split="heldout")
        TripletSampler(dataset, gaps=3, split=None).sample()

    def test_deterministic_seeding_and_state(self, make_dataset):
        dataset = make_dataset(LENGTHS)
        one, two = (TripletSampler(dataset, gaps=(3, 4), seed=7) for _ in range(2))
        assert (one.sample() == two.sample()).all()
        other = TripletSampler(dataset, gaps=(3, 4), seed=8).sample()
        assert not torch.equal(other[INDEX_KEY], two.sample()[INDEX_KEY])
        state = one.state_dict()
        expected = one.sample()
        one.load_state_dict(state)
        assert (one.sample() == expected).all()
        batches = iter(TripletSampler(dataset, gaps=(3, 4), seed=7))
        assert (next(batches) == TripletSampler(dataset, gaps=(3, 4), seed=7).sample()).all()

    def test_short_episodes_skipped_with_count(self, make_dataset, caplog):
        dataset = make_dataset(LENGTHS, heldout_fraction=0.0)
        with caplog.at_level(logging.INFO, logger="dlam.data.samplers"):
            sampler = TripletSampler(dataset, batch_size=128, gaps=11)
        assert "skipping 3 of 8 episodes shorter than 23 frames" in caplog.text
        assert set(sampler.sample()["episode"].tolist()) == {0, 3, 4, 5, 7}
        with pytest.raises(ValueError, match="91 frames needed"):
            TripletSampler(dataset, gaps=45)

    def test_bad_arguments(self, make_dataset):
        dataset = make_dataset(LENGTHS)
        with pytest.raises(KeyError, match=r"'top'.*corner2"):
            TripletSampler(dataset, cameras=["top"])
        with pytest.raises(ValueError, match="gaps"):
            TripletSampler(dataset, gaps=0)
        with pytest.raises(KeyError, match="valid splits"):
            TripletSampler(dataset, split="val")

    def test_path_and_benchmark(self, make_dataset):
        dataset = make_dataset(LENGTHS)
        assert TripletSampler(dataset.path, gaps=2).sample().batch_size == (32,)
        assert benchmark_sampling(dataset, 32, gaps=2, num_batches=5) > 0


class TestTorchRLTripletBuffer:
    def test_replay_buffer_yields_the_triplet_batch(self, make_dataset):
        from dlam.data import make_triplet_buffer

        dataset = make_dataset(LENGTHS)
        buffer = make_triplet_buffer(dataset, camera="corner2", batch_size=32, gaps=(2, 5), seed=3)
        for _ in range(10):
            batch = buffer.sample()
            assert batch.batch_size == (32,)
            assert batch["pixels"].shape == (32, 3, 3, 8, 8)
            assert set(batch["gap"].tolist()) <= {2, 5}
            _check_batch(dataset, batch)  # inside train episodes, frames exactly k apart

    def test_same_seed_same_stream_and_matches_triplet_sampler(self, make_dataset):
        from dlam.data import make_triplet_buffer

        dataset = make_dataset(LENGTHS)
        a = make_triplet_buffer(dataset, camera="corner2", batch_size=16, seed=4)
        b = make_triplet_buffer(dataset, camera="corner2", batch_size=16, seed=4)
        sampler = TripletSampler(dataset, batch_size=16, gaps=10, cameras="corner2", seed=4)
        for _ in range(3):
            x, y, z = a.sample(), b.sample(), sampler.sample()
            assert torch.equal(x["pixels"], y["pixels"])
            for key in ("pixels", "episode", INDEX_KEY, "gap"):
                assert torch.equal(x[key], z[key]), key
