"""Open-loop replay of a freshly collected MetaWorld dataset through its collection env."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import torch

from dlam.data import EpisodeDataset, EpisodeDatasetWriter, collect_metaworld
from dlam.envs import METAWORLD_PRESETS, make_metaworld_env
from dlam.eval import ReplayResult, replay_demonstrations
from dlam.eval.demo_replay import main

pytestmark = pytest.mark.mujoco


@pytest.fixture(scope="module")
def reach_data(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """One noisy expert reach episode (16 px corner2), ended at its first success."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        return collect_metaworld(
            tmp_path_factory.mktemp("data") / "mw",
            tasks=["reach"],
            episodes_per_task=1,
            cameras=["corner2"],
            resolution=16,
            max_episode_steps=60,
            action_noise_std=0.1,
            terminate_on_success=True,
            heldout_fraction=0.0,
            seed=3,
            progress=False,
        )
    finally:
        torch.set_num_threads(threads)


def shifted_seed_env(task: str, *, seed: int, **kwargs):
    """The collection's env, but with the next seed (other object and goal placements)."""
    return make_metaworld_env(task, seed=seed + 1, **kwargs)


class TestReplayDemonstrations:
    def test_replay_reproduces_states_images_and_success(self, reach_data):
        dataset = EpisodeDataset.load(reach_data)
        (record,) = dataset.episodes
        assert record.success is True and record.length < 60  # ended by its success
        (result,) = replay_demonstrations(reach_data)
        assert result == ReplayResult(
            episode=0,
            task="reach",
            seed=result.seed,
            steps=record.length,
            recorded_success=True,
            replayed_success=True,
            max_state_error=0.0,
            max_image_error=0.0,
            image_errors={"corner2": 0.0},
            first_divergent_step=None,
            ended_early=False,
        )
        assert result.agrees

    def test_another_seed_disagrees(self, reach_data):
        (result,) = replay_demonstrations(reach_data, make_env=shifted_seed_env)
        # the hand follows the open-loop actions whatever the goal: its states still match...
        assert result.max_state_error == 0.0
        # ...but the goal moved: the replay reaches it at another step
        assert result.ended_early or result.replayed_success != result.recorded_success
        assert not result.agrees

    def test_evaluation_preset_env(self, reach_data):
        """The ALAM protocol's env: the same dynamics; the same corner2 frames only where the
        preset leaves that camera where the collection had it."""
        moved = "corner2" in (METAWORLD_PRESETS["alam"].get("camera_positions") or {})
        (result,) = replay_demonstrations(reach_data, preset="alam")
        assert result.max_state_error == 0.0 and result.replayed_success is True
        assert (result.max_image_error > 10) == moved, result
        assert result.agrees != moved

    def test_collection_under_a_preset_replays_in_that_preset_by_default(self, tmp_path):
        """Data collected with ``env_preset=alam`` (corner2 moved) replay exactly without naming
        the preset: the replay reads it from the dataset."""
        threads = torch.get_num_threads()
        torch.set_num_threads(1)
        try:
            path = collect_metaworld(
                tmp_path / "mw_alam",
                tasks=["reach"],
                episodes_per_task=1,
                cameras=["corner2"],
                resolution=16,
                max_episode_steps=20,
                env_preset="alam",
                heldout_fraction=0.0,
                progress=False,
            )
            (result,) = replay_demonstrations(path)
            (default_pose,) = replay_demonstrations(path, preset="default")
        finally:
            torch.set_num_threads(threads)
        assert result.agrees and result.max_image_error == 0.0
        assert default_pose.max_image_error > 10  # the same episode from corner2's default pose

    def test_command_line(self, reach_data, tmp_path, capsys):
        out = tmp_path / "replay.json"
        assert main([str(reach_data), "--no-images", "--json", str(out)]) == 0
        (row,) = json.loads(out.read_text())
        assert row["max_state_error"] == 0.0 and row["max_image_error"] is None
        assert row["agrees"] is True and row["replayed_success"] is True
        assert "1 of 1 episodes agree with their recording." in capsys.readouterr().out

    def test_refuses_a_dataset_of_another_source(self, tmp_path):
        with EpisodeDatasetWriter(tmp_path / "d", cameras=["corner2"], resolution=16, fps=10) as w:
            w.add_episode(
                {"corner2": torch.zeros(2, 3, 16, 16, dtype=torch.uint8)},
                task="reach",
                actions=torch.zeros(2, 4),
                states=torch.zeros(2, 4),
            )
        with pytest.raises(ValueError, match=r"only 'metaworld' datasets"):
            replay_demonstrations(tmp_path / "d")
