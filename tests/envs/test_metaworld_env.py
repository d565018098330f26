"""The MetaWorld TorchRL env: specs, keys, image orientation, seeding, errors, ParallelEnv."""

from __future__ import annotations

import functools
import pickle
from collections.abc import Iterator
from pathlib import Path

import hydra
import numpy as np
import pytest
import torch
import yaml
from tensordict import TensorDictBase
from torchrl.envs import ParallelEnv, ToyVLAEnv, TransformedEnv
from torchrl.envs.utils import check_env_specs

from dlam.envs import (
    FLIPPED_CAMERAS,
    FULL_STATE_KEY,
    METAWORLD_CAMERAS,
    METAWORLD_INSTRUCTIONS,
    LanguageInstruction,
    RenderCameras,
    make_metaworld_env,
)
from dlam.keys import EPISODE_KEY, INSTRUCTION_KEY, STATE_KEY, SUCCESS_KEY, image_key
from dlam.recipes import CONFIG_DIR

pytestmark = pytest.mark.mujoco

TASK = "drawer-close"
RES = 32
CAMERAS = ("corner", "corner2", "corner4", "gripperPOV")
STEPS = 12
ENV_CONFIG_DIR = Path(CONFIG_DIR) / "env"


@pytest.fixture(scope="module")
def env() -> Iterator[TransformedEnv]:
    env = make_metaworld_env(TASK, cameras=CAMERAS, resolution=RES, max_episode_steps=50)
    yield env
    env.close()


@pytest.fixture(scope="module")
def rollout(env: TransformedEnv) -> TensorDictBase:
    return env.rollout(STEPS)


def wood_fraction(frame: torch.Tensor) -> torch.Tensor:
    """Per-pixel 'table wood' mask of a ``uint8 [3, H, W]`` frame (brown: R > G > B)."""
    r, g, b = frame.int()
    return ((r - b > 30) & (g - b > 10) & (r - g < 60) & (r > 60)).float()


def table_below_score(frame: torch.Tensor) -> float:
    """Wood fraction of the bottom half minus that of the top half (> 0: table below)."""
    wood = wood_fraction(frame)
    half = wood.shape[0] // 2
    return float(wood[half:].mean() - wood[:half].mean())


class TestSpecsAndKeys:
    def test_check_env_specs(self, env: TransformedEnv) -> None:
        check_env_specs(env)

    def test_keys_shapes_dtypes(self, env: TransformedEnv, rollout: TensorDictBase) -> None:
        assert rollout.batch_size == (STEPS,)
        for td in (rollout, rollout["next"]):
            for camera in CAMERAS:
                frame = td[image_key(camera)]
                assert frame.dtype == torch.uint8 and frame.shape == (STEPS, 3, RES, RES)
            full_state, state = td[FULL_STATE_KEY], td[STATE_KEY]
            assert full_state.dtype == state.dtype == torch.float32
            assert full_state.shape == (STEPS, 39) and state.shape == (STEPS, 4)
            torch.testing.assert_close(state, full_state[:, :4])
            assert td[SUCCESS_KEY].dtype == torch.bool and td[SUCCESS_KEY].shape == (STEPS, 1)
            assert td[EPISODE_KEY].dtype == torch.int64 and td[EPISODE_KEY].shape == (STEPS,)
            assert td[INSTRUCTION_KEY] == [METAWORLD_INSTRUCTIONS[TASK]] * STEPS
        spec = env.full_action_spec["action"]
        assert spec.shape == (4,) and spec.dtype == torch.float32
        assert spec.space.low.eq(-1).all() and spec.space.high.eq(1).all()

    def test_frames_follow_the_simulation(self, rollout: TensorDictBase) -> None:
        frames = rollout["next", "observation", "image", "corner2"].float()
        assert (frames[-1] - frames[0]).abs().mean() > 0.5  # the random arm moved

    def test_cameras_differ(self, rollout: TensorDictBase) -> None:
        frames = [rollout["next", "observation", "image", camera][-1].float() for camera in CAMERAS]
        for i in range(len(frames)):
            for j in range(i + 1, len(frames)):
                assert (frames[i] - frames[j]).abs().mean() > 5, (CAMERAS[i], CAMERAS[j])


class TestOrientation:
    @pytest.mark.parametrize("camera", ["corner", "corner2", "corner4"])
    def test_table_is_in_the_lower_half(self, rollout: TensorDictBase, camera: str) -> None:
        for frame in (rollout[0][image_key(camera)], rollout[-1]["next"][image_key(camera)]):
            assert table_below_score(frame) > 0.1
            # the same frame as MuJoCo renders it (rotated 180 degrees) fails the check
            assert table_below_score(frame.flip((1, 2))) < -0.1

    def test_flip_table_matches_camera_geometry(self, env: TransformedEnv) -> None:
        env.reset()
        model, data = env.base_env.mujoco_model, env.base_env.mujoco_data
        for camera in METAWORLD_CAMERAS:
            axes = data.cam_xmat[model.camera(camera).id].reshape(3, 3)  # columns: x, y, -look
            up_z, look_z = axes[2, 1], -axes[2, 2]
            if abs(look_z) > 0.9:  # looks straight down: far side of the table on top
                assert camera not in FLIPPED_CAMERAS and axes[1, 1] > 0.9, camera
            else:  # raw image-up pointing down in the world means a 180 degree rotation
                assert (up_z < 0) == (camera in FLIPPED_CAMERAS), camera

    def test_camera_positions_override(self) -> None:
        # corner4 is corner2's orientation at the position the ALAM preset moves corner2 to
        env = make_metaworld_env(
            TASK,
            cameras=("corner2", "corner4"),
            resolution=RES,
            camera_positions={"corner2": [0.75, 0.075, 0.7]},
        )
        td = env.reset()
        torch.testing.assert_close(td[image_key("corner2")], td[image_key("corner4")])
        env.close()


class TestSeedingAndEpisodes:
    @staticmethod
    def placements(env: TransformedEnv, episodes: int = 3) -> tuple[torch.Tensor, list[int]]:
        """Object and goal positions of the next episodes, and their episode indices."""
        states, indices = [], []
        for _ in range(episodes):
            td = env.reset()
            states.append(td[FULL_STATE_KEY][[4, 5, 6, 36, 37, 38]])
            indices.append(int(td[EPISODE_KEY]))
        return torch.stack(states), indices

    def test_seed_reproduces_episodes(self) -> None:
        make = functools.partial(make_metaworld_env, "pick-place", render=False)
        first, indices = self.placements(make(seed=3))
        again, _ = self.placements(make(seed=3))
        other, _ = self.placements(make(seed=4))
        reseeded_env = make(seed=7)
        reseeded_env.reset()
        reseeded_env.set_seed(3)
        reseeded, reseeded_indices = self.placements(reseeded_env)
        assert indices == reseeded_indices == [0, 1, 2]
        torch.testing.assert_close(first, again)
        torch.testing.assert_close(first, reseeded)
        assert not torch.equal(first, other)
        assert not torch.equal(first[0], first[1])  # episodes differ within a run

    def test_time_limit_beyond_metaworlds_own(self) -> None:
        env = make_metaworld_env("reach", render=False, max_episode_steps=501)
        td = env.rollout(600)
        assert td.shape == (501,) and td["next", "truncated"][-1].item()
        assert not td["next", "done"][:-1].any()


class TestErrors:
    @pytest.fixture
    def no_simulator(self, monkeypatch: pytest.MonkeyPatch) -> None:
        def fail(*args, **kwargs):
            raise AssertionError("a simulator was built before validation")

        monkeypatch.setattr("dlam.envs.metaworld.metaworld.make_mt_envs", fail)

    @pytest.mark.usefixtures("no_simulator")
    def test_bad_names_raise_before_any_simulator(self) -> None:
        with pytest.raises(ValueError, match="Unknown MetaWorld task 'reachh'.*reach-wall"):
            make_metaworld_env("reachh")
        with pytest.raises(ValueError, match="Unknown MetaWorld camera.*corner2"):
            make_metaworld_env("reach", cameras=["front"])
        with pytest.raises(ValueError, match="Unknown MetaWorld camera"):
            make_metaworld_env("reach", camera_positions={"front": [0, 0, 1]})
        with pytest.raises(ValueError, match="resolution must be positive"):
            make_metaworld_env("reach", resolution=0)
        with pytest.raises(ValueError, match="max_episode_steps must be positive"):
            make_metaworld_env("reach", max_episode_steps=0)

    def test_transform_arguments(self) -> None:
        with pytest.raises(ValueError, match="distinct"):
            RenderCameras(["corner2", "corner2"])
        with pytest.raises(ValueError, match="one key per camera"):
            RenderCameras(["corner2"], out_keys=["a", "b"])
        with pytest.raises(ValueError, match="non-empty string"):
            LanguageInstruction("")

    def test_render_needs_a_mujoco_base_env(self) -> None:
        env = TransformedEnv(ToyVLAEnv(), RenderCameras(["corner2"], resolution=RES))
        with pytest.raises(RuntimeError, match="mujoco_model.*ToyVLAEnv"):
            env.reset()


class TestRenderCamerasCopies:
    def test_copies_drop_the_renderer(self, env: TransformedEnv, rollout: TensorDictBase) -> None:
        transform = env.transform[-1]
        assert isinstance(transform, RenderCameras) and transform.renderer is not None
        assert transform.clone().renderer is None
        assert pickle.loads(pickle.dumps(transform)).renderer is None


class TestConfigs:
    def test_hydra_instantiates_the_preset(self) -> None:
        config = yaml.safe_load((ENV_CONFIG_DIR / "metaworld_lerobot.yaml").read_text())
        env = hydra.utils.instantiate(config, task="reach", render=False)
        assert env.base_env.task_name == "reach-v3"
        assert env.rollout(500).shape[0] == 400  # the preset's episode length
        env.close()


class TestParallel:
    def test_parallel_env_two_workers(self) -> None:
        make = functools.partial(make_metaworld_env, "reach", cameras=["corner2"], resolution=RES)
        # spawn (the default): forking a process that already rendered with osmesa deadlocks
        env = ParallelEnv(2, make, mp_start_method="spawn")
        try:
            env.set_seed(5)
            td = env.rollout(4)
        finally:
            env.close()
        assert td.batch_size == (2, 4)
        assert td["next"][image_key("corner2")].shape == (2, 4, 3, RES, RES)
        assert td["next"][image_key("corner2")].dtype == torch.uint8
        goals = td[FULL_STATE_KEY][:, 0, -3:]
        assert not torch.equal(goals[0], goals[1])  # workers get different seeds
        assert np.all(np.asarray(td[INSTRUCTION_KEY][0]) == METAWORLD_INSTRUCTIONS["reach"])
