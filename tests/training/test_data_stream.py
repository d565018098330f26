"""Resumable, rank-sharded triplet streams."""

from __future__ import annotations

import pytest
import torch

from dlam.training import TripletStream, make_triplet_source, step_generator

SYNTHETIC = {"source": "synthetic", "num_episodes": 4, "episode_length": 12, "gap": 2}


def stream(**kwargs) -> TripletStream:
    kwargs = {"image_size": 16, "batch_size": 8, "seed": 1, **kwargs}
    return make_triplet_source(SYNTHETIC, **kwargs)


class TestTripletStream:
    def test_batches_are_a_function_of_seed_and_step(self):
        a, b = stream(), stream()
        first = [next(a) for _ in range(3)]
        assert torch.equal(first[2]["pixels"], b.batch(3)["pixels"])
        assert not torch.equal(first[0]["index"], first[1]["index"])
        assert not torch.equal(stream(seed=2).batch(1)["index"], first[0]["index"])

    def test_shards_concatenate_to_the_global_batch(self):
        whole = stream().batch(5)
        shards = [stream(rank=r, world_size=4).batch(5) for r in range(4)]
        assert all(s.batch_size == torch.Size([2]) for s in shards)
        for key in ("pixels", "episode", "index", "gap"):
            assert torch.equal(torch.cat([s[key] for s in shards]), whole[key])

    def test_resume_from_state(self):
        a = stream()
        for _ in range(4):
            next(a)
        b = stream()
        b.load_state_dict(a.state_dict())
        assert torch.equal(next(a)["pixels"], next(b)["pixels"])
        with pytest.raises(ValueError, match="seed"):
            stream(seed=9).load_state_dict(a.state_dict())

    def test_batch_contents(self):
        batch = stream().batch(1)
        assert batch["pixels"].shape == (8, 3, 3, 16, 16) and batch["pixels"].dtype == torch.uint8
        assert (batch["gap"] == 2).all()

    def test_errors(self):
        with pytest.raises(ValueError, match="divisible by the number of processes 3"):
            stream(world_size=3)
        with pytest.raises(ValueError, match="no 'source' key"):
            make_triplet_source({}, image_size=16, batch_size=2, seed=0)
        with pytest.raises(ValueError, match="set data.path"):
            make_triplet_source({"source": "metaworld"}, image_size=16, batch_size=2, seed=0)

    def test_translation_video(self):
        source = {**SYNTHETIC, "video": "translation"}
        batch = make_triplet_source(source, image_size=16, batch_size=2, seed=0).batch(1)
        assert batch["pixels"].shape == (2, 3, 3, 16, 16)
        with pytest.raises(ValueError, match="expected one of"):
            make_triplet_source(
                {**SYNTHETIC, "video": "noise"}, image_size=16, batch_size=2, seed=0
            )

    def test_step_generator_decorrelates(self):
        draws = {tuple(torch.rand(2, generator=step_generator(0, s)).tolist()) for s in range(50)}
        assert len(draws) == 50


class TestOnDiskDataset:
    def test_reads_a_collected_dataset(self, tmp_path):
        from dlam.data import EpisodeDatasetWriter

        path = tmp_path / "dataset"
        with EpisodeDatasetWriter(path, cameras=["cam"], resolution=16, fps=10) as writer:
            for _ in range(3):
                frames = torch.randint(0, 255, (20, 3, 16, 16), dtype=torch.uint8)
                writer.add_episode({"cam": frames}, task="t")
        source = {"source": "video_folder", "path": str(path)}
        sampler = {"gaps": 3, "cameras": None, "split": None}
        whole = make_triplet_source(source, sampler=sampler, image_size=16, batch_size=4, seed=0)
        half = make_triplet_source(
            source, sampler=sampler, image_size=16, batch_size=4, seed=0, rank=1, world_size=2
        )
        batch = whole.batch(2)
        assert batch["pixels"].shape == (4, 3, 3, 16, 16) and (batch["gap"] == 3).all()
        assert torch.equal(half.batch(2)["pixels"], batch["pixels"][2:])
        with pytest.raises(ValueError, match="model_size.image_size is 32"):
            make_triplet_source(source, sampler=sampler, image_size=32, batch_size=4, seed=0)
