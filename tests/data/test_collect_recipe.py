"""The collect recipe on fake MetaWorld rollouts (no MuJoCo), and its config."""

from __future__ import annotations

import pytest
import torch
from datagen import gray_ramp, write_video
from hydra import compose, initialize_config_dir
from tensordict import NonTensorStack, TensorDict

from dlam.data import (
    IncompleteDatasetError,
    collect_metaworld,
    episode_from_rollout,
    episode_seed,
    load_dataset,
)
from dlam.keys import image_key
from dlam.recipes import CONFIG_DIR, collect

CAMERAS = ("corner2", "gripperPOV")


def fake_rollout(seed: int, steps: int, resolution: int, cameras=CAMERAS) -> TensorDict:
    """A rollout ``[T]`` with the keys of dlam.envs; pixels hold ``seed % 256``."""
    images = {
        image_key(c): torch.full((steps, 3, resolution, resolution), seed % 256, dtype=torch.uint8)
        for c in cameras
    }
    success = torch.zeros(steps, 1, dtype=torch.bool)
    success[-1] = True
    return TensorDict(
        {
            **images,
            ("observation", "state"): torch.randn(steps, 39, dtype=torch.float64),
            "action": torch.full((steps, 4), float(seed)),
            ("next", "success"): success,
            "language_instruction": NonTensorStack(*["reach the goal"] * steps),
        },
        batch_size=[steps],
    )


class FakeEnv:
    def __init__(self, task, *, cameras, resolution, max_episode_steps, seed, terminate_on_success):
        self.seed, self.resolution, self.cameras = seed, resolution, cameras
        self.closed = False

    def rollout(self, max_steps, policy, break_when_any_done=True):
        policy()
        return fake_rollout(self.seed, max_steps, self.resolution, self.cameras)

    def close(self):
        self.closed = True


class FakePolicy:
    calls = 0
    fail_at: int | None = None

    def __init__(self, task, *, noise_std, noise_hold_steps, seed):
        self.task = task

    def __call__(self):
        FakePolicy.calls += 1
        if FakePolicy.calls == FakePolicy.fail_at:
            raise KeyboardInterrupt


@pytest.fixture(autouse=True)
def _reset_policy():
    FakePolicy.calls, FakePolicy.fail_at = 0, None


def _collect(path, **kwargs):
    return collect_metaworld(
        path,
        tasks=["reach", "push"],
        episodes_per_task=3,
        cameras=CAMERAS,
        resolution=8,
        max_episode_steps=6,
        seed=1,
        progress=False,
        make_env=FakeEnv,
        make_policy=FakePolicy,
        **kwargs,
    )


class TestEpisodeFromRollout:
    def test_keys(self):
        episode = episode_from_rollout(fake_rollout(3, 5, 8), CAMERAS)
        assert episode["frames"]["corner2"].shape == (5, 3, 8, 8)
        assert episode["success"] is True and episode["instruction"] == "reach the goal"
        assert episode["actions"].shape == (5, 4) and episode["states"].shape == (5, 39)

    def test_missing_camera(self):
        with pytest.raises(KeyError, match=r"\['topview'\].*corner2"):
            episode_from_rollout(fake_rollout(3, 5, 8), ["topview"])


class TestCollectMetaWorld:
    def test_collect(self, tmp_path):
        dataset = load_dataset(_collect(tmp_path / "mw"))
        assert dataset.num_episodes == 6 and dataset.num_frames == 36
        assert dataset.tasks == ("reach", "push")
        sources = [e.source for e in dataset.episodes]
        assert sources[:2] == ["metaworld/reach/0", "metaworld/reach/1"]
        assert all(e.success for e in dataset.episodes)
        assert dataset.states.dtype == torch.float32
        seeds = {
            episode_seed(1, e.task, int(e.source.split("/")[-1])) % 256 for e in dataset.episodes
        }
        assert len(seeds) == 6  # distinct rollout seeds
        assert dataset.metadata["info"]["episodes_per_task"] == 3

    def test_resume_after_interrupt(self, tmp_path):
        FakePolicy.fail_at = 4
        with pytest.raises(KeyboardInterrupt):
            _collect(tmp_path / "mw")
        with pytest.raises(IncompleteDatasetError, match="incomplete"):
            load_dataset(tmp_path / "mw")
        resumed = load_dataset(_collect(tmp_path / "mw"))
        FakePolicy.fail_at = None
        fresh = load_dataset(_collect(tmp_path / "fresh"))
        assert torch.equal(resumed.frames("corner2"), fresh.frames("corner2"))
        assert [e.source for e in resumed.episodes] == [e.source for e in fresh.episodes]
        calls = FakePolicy.calls
        _collect(tmp_path / "mw")  # finished: nothing to do
        assert FakePolicy.calls == calls


def _config(overrides):
    with initialize_config_dir(config_dir=CONFIG_DIR, version_base=None):
        return compose(config_name="collect", overrides=overrides)


class TestRecipeConfig:
    def test_metaworld_config(self, tmp_path):
        cfg = _config(
            [
                f"data.path={tmp_path / 'mw'}",
                "data.tasks=[reach]",
                "data.episodes_per_task=2",
                "data.max_episode_steps=4",
                "data.resolution=8",
                "progress=false",
            ]
        )
        assert cfg.data.source == "metaworld" and list(cfg.data.cameras) == list(CAMERAS)
        path = collect.run(cfg, make_env=FakeEnv, make_policy=FakePolicy)
        assert load_dataset(path).num_frames == 8

    def test_video_folder_config(self, tmp_path):
        (tmp_path / "videos").mkdir()
        write_video(tmp_path / "videos" / "a.mp4", gray_ramp(5, 16, 16))
        cfg = _config(
            [
                "data=video_folder",
                f"data.src={tmp_path / 'videos'}",
                f"data.path={tmp_path / 'vf'}",
                "data.resolution=8",
                "progress=false",
            ]
        )
        assert load_dataset(collect.run(cfg)).frames("video").shape == (5, 3, 8, 8)

    def test_lerobot_config_and_errors(self, tmp_path):
        cfg = _config(["data=lerobot", f"data.path={tmp_path / 'lr'}"])
        with pytest.raises(ValueError, match="data.src"):
            collect.run(cfg)
        cfg.data.source = "webdataset"
        with pytest.raises(ValueError, match="valid sources"):
            collect.run(cfg)
