"""Resumable, rank-sharded batch streams: triplets and policy action chunks."""

from __future__ import annotations

import pytest
import torch

from dlam.data import EpisodeDataset, EpisodeDatasetWriter
from dlam.data.policy_dataset import PolicyChunkSampler
from dlam.keys import ACTION_CHUNK_KEY, INDEX_KEY, INSTRUCTION_KEY
from dlam.training import (
    BatchStream,
    PolicyBatchStream,
    TripletStream,
    make_triplet_source,
    step_generator,
)

SYNTHETIC = {"source": "synthetic", "num_episodes": 4, "episode_length": 12, "gap": 2}


def stream(**kwargs) -> TripletStream:
    kwargs = {"image_size": 16, "batch_size": 8, "seed": 1, **kwargs}
    return make_triplet_source(SYNTHETIC, **kwargs)


class TestTripletStream:
    def test_batches_are_a_function_of_seed_and_step(self):
        a, b = stream(), stream()
        first = [next(a) for _ in range(3)]
        assert torch.equal(first[2]["pixels"], b.batch(3)["pixels"])
        assert not torch.equal(first[0][INDEX_KEY], first[1][INDEX_KEY])
        assert not torch.equal(stream(seed=2).batch(1)[INDEX_KEY], first[0][INDEX_KEY])

    def test_shards_concatenate_to_the_global_batch(self):
        whole = stream().batch(5)
        shards = [stream(rank=r, world_size=4).batch(5) for r in range(4)]
        assert all(s.batch_size == torch.Size([2]) for s in shards)
        for key in ("pixels", "episode", INDEX_KEY, "gap"):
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

    def test_is_a_batch_stream(self):
        assert isinstance(stream(), BatchStream)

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


def write_action_dataset(path) -> EpisodeDataset:
    """Two 6-frame episodes of one 8 px camera with 2-dim actions."""
    with EpisodeDatasetWriter(path, cameras=["cam"], resolution=8, fps=10) as writer:
        for task in ("a", "b"):
            frames = torch.randint(0, 255, (6, 3, 8, 8), dtype=torch.uint8)
            writer.add_episode({"cam": frames}, task=task, actions=torch.rand(6, 2))
    return EpisodeDataset.load(path)


class TestPolicyBatchStream:
    def policy_stream(self, dataset, **kwargs) -> PolicyBatchStream:
        sampler = PolicyChunkSampler(dataset, horizon=2, views=["cam"], split=None, seed=3)
        return PolicyBatchStream(sampler, global_batch_size=4, **kwargs)

    def test_one_process_yields_the_sampler_batches(self, tmp_path):
        dataset = write_action_dataset(tmp_path / "d")
        policy_stream = self.policy_stream(dataset)
        assert isinstance(policy_stream, BatchStream)
        sampler = PolicyChunkSampler(dataset, horizon=2, views=["cam"], split=None, seed=3)
        for _ in range(2):
            expected = sampler.sample(4)
            assert torch.equal(next(policy_stream)[ACTION_CHUNK_KEY], expected[ACTION_CHUNK_KEY])

    def test_shards_concatenate_to_the_global_batch(self, tmp_path):
        dataset = write_action_dataset(tmp_path / "d")
        whole = next(self.policy_stream(dataset))
        shards = [next(self.policy_stream(dataset, rank=r, world_size=2)) for r in range(2)]
        assert all(s.batch_size == torch.Size([2]) for s in shards)
        for key in (ACTION_CHUNK_KEY, INDEX_KEY, "episode"):
            assert torch.equal(torch.cat([s[key] for s in shards]), whole[key])
        assert [*shards[0][INSTRUCTION_KEY], *shards[1][INSTRUCTION_KEY]] == list(
            whole[INSTRUCTION_KEY]
        )

    def test_resume_and_transform(self, tmp_path):
        dataset = write_action_dataset(tmp_path / "d")

        def double(batch):
            return batch.set("doubled", batch[ACTION_CHUNK_KEY] * 2)

        a = self.policy_stream(dataset, transform=double)
        next(a)
        b = self.policy_stream(dataset, transform=double)
        b.load_state_dict(a.state_dict())
        batch = next(a)
        assert torch.equal(next(b)["doubled"], batch["doubled"])
        assert torch.equal(batch["doubled"], batch[ACTION_CHUNK_KEY] * 2)

    def test_errors(self, tmp_path):
        with pytest.raises(ValueError, match="divisible by the number of processes 3"):
            self.policy_stream(write_action_dataset(tmp_path / "d"), world_size=3)
