"""assign_splits and EpisodeDataset.split."""

from __future__ import annotations

import pytest
import torch

from dlam.data import assign_splits


class TestAssignSplits:
    def test_deterministic_and_seeded(self):
        tasks = [f"t{i % 5}" for i in range(50)]
        first = assign_splits(tasks, heldout_fraction=0.2, seed=3)
        assert first == assign_splits(tasks, heldout_fraction=0.2, seed=3)
        assert first != assign_splits(tasks, heldout_fraction=0.2, seed=4)

    def test_stratified_per_task(self):
        tasks = [f"t{i % 5}" for i in range(50)]
        splits = assign_splits(tasks, heldout_fraction=0.2, seed=0)
        for task in set(tasks):
            held = [s for t, s in zip(tasks, splits, strict=True) if t == task]
            assert held.count("heldout") == 2

    def test_one_episode_per_task_still_holds_out(self):
        tasks = [f"t{i}" for i in range(20)]
        assert assign_splits(tasks, heldout_fraction=0.1, seed=0).count("heldout") == 2

    def test_edges(self):
        assert assign_splits(["a"], heldout_fraction=0.5) == ["train"]
        assert assign_splits(["a", "a"], heldout_fraction=0.0) == ["train", "train"]
        assert sorted(assign_splits(["a", "a"], heldout_fraction=0.01)) == ["heldout", "train"]
        with pytest.raises(ValueError, match="heldout_fraction"):
            assign_splits(["a"], heldout_fraction=1.0)


class TestDatasetSplit:
    def test_split_covers_episodes(self, make_dataset):
        dataset = make_dataset([5] * 12, heldout_fraction=0.25, split_seed=1)
        train, heldout = dataset.split("train"), dataset.split("heldout")
        assert len(heldout) == 3
        assert torch.equal(torch.cat([train, heldout]).sort().values, torch.arange(12))
        again = make_dataset([5] * 12, heldout_fraction=0.25, split_seed=1)
        assert torch.equal(again.split("heldout"), heldout)
