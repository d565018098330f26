"""The LIBERO pick-and-place expert: goal parsing, privileged keys, success on fixed init states.

Tests that build an env need the ``libero`` extra and its set-up step; without them they skip
(as in ``test_libero_env.py``). The env has no cameras (the expert reads privileged state
only), so an episode takes ~3-8 s on 2 busy cores.
"""

from __future__ import annotations

import math

import pytest
import torch
from tensordict import TensorDict
from torchrl.envs.utils import check_env_specs

from dlam.envs import make_libero_env
from dlam.envs.experts import (
    PICK_PLACE_PHASES,
    LiberoPickPlaceExpert,
    LiberoPickPlaceGains,
    PickPlaceGoal,
    WaypointGains,
    pick_place_goal,
)
from dlam.envs.experts.libero import _quat_to_matrix, _segment_hits_boxes
from dlam.envs.libero import OBJECT_GRASPED_KEY, OBJECT_POSE_KEY
from dlam.keys import SUCCESS_KEY, image_key

pytestmark = pytest.mark.mujoco

#: (suite, task, object, target, target body, relation) of the tasks the tests build
TASKS = [
    ("libero_object", 0, "alphabet_soup_1", "basket_1_contain_region", "basket_1", "in"),
    ("libero_spatial", 0, "akita_black_bowl_1", "plate_1", "plate_1", "on"),
]
#: init states the success test runs per task (episode limits: the openpi preset's)
SUCCESS_INITS = (0, 1)
MAX_STEPS = {"libero_object": 280, "libero_spatial": 220}


def _words(name: str) -> list[str]:
    """``"akita_black_bowl_1"`` -> ``["akita", "black", "bowl"]`` (no instance number)."""
    return [part for part in name.split("_") if not part.isdigit()]


@pytest.fixture(scope="module", params=TASKS, ids=[f"{t[0]}-{t[1]}" for t in TASKS])
def task_env(request: pytest.FixtureRequest, libero_extra: None):
    suite, task = request.param[:2]
    env = make_libero_env(
        suite, task, cameras=(), privileged=True, max_episode_steps=MAX_STEPS[suite]
    )
    yield request.param, env
    env.close()


class TestGoalParsing:
    """:func:`pick_place_goal` on hand-made problems (no extra needed)."""

    def test_on_object(self) -> None:
        goal = pick_place_goal({"goal_state": [["On", "bowl_1", "plate_1"]], "regions": {}})
        assert goal == PickPlaceGoal("on", "bowl_1", "plate_1", "plate_1", False)

    def test_in_region(self) -> None:
        problem = {
            "goal_state": [["in", "soup_1", "basket_1_contain_region"]],
            "regions": {"basket_1_contain_region": {"target": "basket_1"}},
        }
        goal = pick_place_goal(problem)
        assert (goal.relation, goal.target_body, goal.target_is_region) == ("in", "basket_1", True)

    @pytest.mark.parametrize(
        "goal_state",
        [[["open", "drawer_1"]], [["on", "a_1", "b_1"], ["on", "c_1", "d_1"]], []],
    )
    def test_not_pick_and_place(self, goal_state: list) -> None:
        with pytest.raises(ValueError, match="one \\(On obj target\\)"):
            pick_place_goal({"goal_state": goal_state, "regions": {}})


class TestHelpers:
    def test_quat_to_matrix(self) -> None:
        half = math.pi / 4  # 90 degrees about z, (x, y, z, w)
        quat = torch.tensor([0.0, 0.0, math.sin(half), math.cos(half)])
        expected = torch.tensor([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
        torch.testing.assert_close(_quat_to_matrix(quat), expected, atol=1e-6, rtol=0)

    def test_segment_hits_boxes(self) -> None:
        start, end = torch.tensor([0.0, 0.0]), torch.tensor([1.0, 0.0])
        low = torch.tensor([[0.4, -0.1], [0.4, 0.2], [1.2, -0.1]])
        high = torch.tensor([[0.6, 0.1], [0.6, 0.3], [1.3, 0.1]])
        assert _segment_hits_boxes(start, end, low, high).tolist() == [True, False, False]


class TestLiberoPickPlaceGains:
    """:class:`LiberoPickPlaceGains` (no extra needed)."""

    def test_defaults_extend_the_shared_gains(self) -> None:
        gains = LiberoPickPlaceGains()
        assert isinstance(gains, WaypointGains)
        assert (gains.hover, gains.yaw_tolerance, gains.grasp_tolerance) == (0.08, 0.1, 0.01)

    def test_resolve(self) -> None:
        gains = LiberoPickPlaceGains.resolve(None, {"hover": 0.1})
        assert gains == LiberoPickPlaceGains(hover=0.1)
        with pytest.raises(TypeError, match="no field 'open_width'"):
            LiberoPickPlaceGains.resolve(gains, {"open_width": 0.07})
        with pytest.raises(ValueError, match="missed_width must be positive"):
            LiberoPickPlaceGains(missed_width=0.0)

    def test_former_module_path(self) -> None:
        import dlam.envs.libero_experts as former
        from dlam.envs.experts import libero_success

        assert former.LiberoPickPlaceExpert is LiberoPickPlaceExpert
        assert former.main is libero_success.main


class TestPrivilegedEnv:
    def test_specs_and_keys(self, task_env) -> None:
        (suite, _, obj, target, body, _), env = task_env
        check_env_specs(env)
        td = env.reset()
        assert image_key("agentview") not in td.keys(True)
        for name in (obj, target, body):
            pose = td[(*OBJECT_POSE_KEY, name)]
            assert pose.shape == (7,) and pose.dtype == torch.float32
            assert pose[3:].norm().item() == pytest.approx(1.0, abs=1e-4)
        assert not td[(*OBJECT_GRASPED_KEY, obj)].item()
        sim = env.robosuite_env.sim
        body_id = env.robosuite_env.obj_body_id[obj]
        torch.testing.assert_close(
            td[(*OBJECT_POSE_KEY, obj)][:3],
            torch.as_tensor(sim.data.body_xpos[body_id], dtype=torch.float32),
        )

    def test_goal_matches_instruction(self, task_env) -> None:
        (_, _, obj, target, body, relation), env = task_env
        goal = pick_place_goal(env.parsed_problem)
        assert (goal.object_name, goal.target_name, goal.target_body, goal.relation) == (
            obj,
            target,
            body,
            relation,
        )
        instruction = env.instruction
        # the object's and the target's names, without brand words, are in the instruction
        assert " ".join(_words(obj)[-2:]) in instruction
        assert _words(body)[-1] in instruction
        assert f" {relation} the " in instruction


class TestLiberoPickPlaceExpert:
    def test_phase_at_reset_is_approach(self, task_env) -> None:
        _, env = task_env
        expert = LiberoPickPlaceExpert.from_env(env)
        env.set_init_state_id(0)
        td = env.reset()
        assert PICK_PLACE_PHASES[expert.phase(td).item()] == "approach"
        action = expert(td)["action"]
        assert action.shape == (7,) and action.dtype == torch.float32
        assert action.abs().max() <= 1 and action[-1] == -1  # open while approaching

    def test_batched(self, task_env) -> None:
        _, env = task_env
        expert = LiberoPickPlaceExpert.from_env(env)
        td = env.reset()
        batch = TensorDict.lazy_stack([td.clone(), td.clone()]).to_tensordict()
        out = expert(batch.select(*expert.in_keys))["action"]
        torch.testing.assert_close(out, expert(td)["action"].expand(2, 7))

    def test_succeeds_on_fixed_init_states(self, task_env) -> None:
        (suite, *_), env = task_env
        expert = LiberoPickPlaceExpert.from_env(env)
        for init in SUCCESS_INITS:
            env.set_init_state_id(init)
            rollout = env.rollout(MAX_STEPS[suite], expert, break_when_any_done=True)
            assert rollout["next", SUCCESS_KEY].any(), (
                f"init state {init}: last phase "
                f"{PICK_PLACE_PHASES[expert.phase(rollout[-1]['next']).item()]}"
            )

    def test_bad_parameter(self, task_env) -> None:
        _, env = task_env
        with pytest.raises(ValueError, match="hover must be positive"):
            LiberoPickPlaceExpert.from_env(env, hover=0.0)
