"""The robosuite TorchRL env: keys, frames the right way up, success, step limit, errors.

Env-building tests need the ``libero`` extra (robosuite 1.4) and skip without it. One Lift env
is shared per module.
"""

from __future__ import annotations

import importlib.util
from collections.abc import Iterator

import mujoco
import numpy as np
import pytest
import torch
from torchrl.envs.utils import check_env_specs

from dlam.envs import OBJECT_STATE_KEY, ROBOSUITE_INSTRUCTIONS, make_robosuite_env
from dlam.envs._robosuite_common import make_render_context_current
from dlam.envs.robosuite import RobosuiteTaskEnv
from dlam.keys import INSTRUCTION_KEY, STATE_KEY, SUCCESS_KEY, image_key

pytestmark = pytest.mark.mujoco

RES = 64
CAMERAS = ("agentview", "robot0_eye_in_hand")
MAX_STEPS = 4
OBJECT_DIMS = {"Lift": 10, "Stack": 23, "PickPlaceCan": 14, "Door": 14}


@pytest.fixture(scope="module")
def env() -> Iterator[RobosuiteTaskEnv]:
    pytest.importorskip("robosuite")
    env = make_robosuite_env("Lift", cameras=CAMERAS, resolution=RES, max_episode_steps=MAX_STEPS)
    yield env
    env.close()


def lift_cube(env: RobosuiteTaskEnv, height: float = 0.1) -> None:
    """Moves Lift's cube ``height`` metres up (a successful state without a policy)."""
    suite_env = env.robosuite_env
    joint = suite_env.cube.joints[0]
    qpos = suite_env.sim.data.get_joint_qpos(joint).copy()
    qpos[2] += height
    suite_env.sim.data.set_joint_qpos(joint, qpos)
    suite_env.sim.forward()


class TestErrors:
    def test_unknown_task(self) -> None:
        with pytest.raises(ValueError, match="valid tasks"):
            make_robosuite_env("NutAssembly")

    def test_unknown_camera(self) -> None:
        with pytest.raises(ValueError, match="agentview"):
            make_robosuite_env("Lift", cameras=["corner2"])

    def test_missing_robosuite_says_how_to_install(self, monkeypatch: pytest.MonkeyPatch) -> None:
        find_spec = importlib.util.find_spec

        def without_robosuite(name: str, *args, **kwargs):
            return None if name == "robosuite" else find_spec(name, *args, **kwargs)

        monkeypatch.setattr(importlib.util, "find_spec", without_robosuite)
        with pytest.raises(ImportError, match=r'pip install -e "\.\[libero\]"'):
            make_robosuite_env("Lift")


class TestRobosuiteEnv:
    def test_check_env_specs(self, env: RobosuiteTaskEnv) -> None:
        check_env_specs(env)

    def test_keys_shapes_dtypes(self, env: RobosuiteTaskEnv) -> None:
        td = env.reset()
        for camera in CAMERAS:
            frame = td[image_key(camera)]
            assert frame.dtype == torch.uint8 and frame.shape == (3, RES, RES)
            assert frame.float().std() > 10
        assert td[STATE_KEY].shape == (8,) and td[STATE_KEY].dtype == torch.float32
        assert td[OBJECT_STATE_KEY].shape == (10,)
        assert td[INSTRUCTION_KEY] == ROBOSUITE_INSTRUCTIONS["Lift"]
        assert td[SUCCESS_KEY].dtype == torch.bool and not td[SUCCESS_KEY].item()
        assert env.action_spec.shape == (7,)

    def test_frames_right_way_up(self, env: RobosuiteTaskEnv) -> None:
        frame = env.reset()[image_key("agentview")].float()
        third = RES // 3
        # the white table fills the bottom of the agent view, the grey floor and robot its top
        assert frame[:, -third:].mean() > frame[:, :third].mean() + 40
        raw = env.robosuite_env._get_observations(force_update=True)["agentview_image"]
        expected = torch.from_numpy(np.ascontiguousarray(raw[::-1])).permute(2, 0, 1).float()
        assert (frame - expected).abs().mean() < 0.05

    def test_step_limit(self, env: RobosuiteTaskEnv) -> None:
        rollout = env.rollout(MAX_STEPS + 3)
        assert rollout.batch_size == (MAX_STEPS,)
        truncated = rollout["next", "truncated"].squeeze(-1).tolist()
        assert truncated == [False] * (MAX_STEPS - 1) + [True]

    def test_success_flag(self, env: RobosuiteTaskEnv) -> None:
        td = env.reset()
        lift_cube(env)
        td["action"] = torch.zeros(7)
        out = env.step(td)["next"]
        assert out[SUCCESS_KEY].dtype == torch.bool and out[SUCCESS_KEY].item()
        assert not out["terminated"].item()  # terminate_on_success is off
        env.terminate_on_success = True
        try:
            assert env.step(out.set("action", torch.zeros(7)))["next", "terminated"].item()
        finally:
            env.terminate_on_success = False

    def test_seeded_placements_repeat(self, env: RobosuiteTaskEnv) -> None:
        env.set_seed(3)
        first = env.reset()[OBJECT_STATE_KEY]
        second = env.reset()[OBJECT_STATE_KEY]
        env.set_seed(3)
        torch.testing.assert_close(env.reset()[OBJECT_STATE_KEY], first)
        assert not torch.equal(first, second)

    def test_fast_render_flags(self, env: RobosuiteTaskEnv) -> None:
        env.reset()
        flags = env.robosuite_env.sim._render_context_offscreen.scn.flags
        assert flags[mujoco.mjtRndFlag.mjRND_SHADOW] == 0
        assert flags[mujoco.mjtRndFlag.mjRND_REFLECTION] == 0


def test_two_envs_in_one_process_render_their_own_scene(env: RobosuiteTaskEnv) -> None:
    td = env.reset().set("action", torch.zeros(7))
    other = make_robosuite_env("Door", cameras=["agentview"], resolution=RES)
    try:
        other.reset()  # the newest GL context is the current one now
        frame = env.step(td)["next", image_key("agentview")]
        make_render_context_current(env.robosuite_env.sim)
        raw = env.robosuite_env._get_observations(force_update=True)["agentview_image"]
        expected = torch.from_numpy(np.ascontiguousarray(raw[::-1])).permute(2, 0, 1)
        # through the wrong context the frame was off by 0.4 grey levels on average
        assert (frame.int() - expected.int()).abs().float().mean() < 0.1
    finally:
        other.close()


@pytest.mark.parametrize("task", ["Stack", "PickPlaceCan", "Door"])
def test_other_tasks_build_and_step(task: str) -> None:
    pytest.importorskip("robosuite")
    env = make_robosuite_env(task, cameras=["agentview"], resolution=32, max_episode_steps=2)
    try:
        rollout = env.rollout(2)
        assert rollout["next", image_key("agentview")].shape == (2, 3, 32, 32)
        assert rollout["next", OBJECT_STATE_KEY].shape == (2, OBJECT_DIMS[task])
        assert rollout["next", INSTRUCTION_KEY] == [ROBOSUITE_INSTRUCTIONS[task]] * 2
    finally:
        env.close()
