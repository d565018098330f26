"""The scripted robosuite experts (Lift, Stack, PickPlaceCan): phases on hand-made
observations, success in the simulator."""

from __future__ import annotations

import math

import pytest
import torch
from tensordict import TensorDict

import dlam.envs.experts
from dlam.envs import (
    OBJECT_STATE_KEY,
    LiftExpertPolicy,
    PickPlaceCanExpertPolicy,
    StackExpertPolicy,
)
from dlam.envs.experts import (
    LiftGains,
    PickPlaceCanGains,
    PlaceGains,
    WaypointGains,
    cube_yaw,
    finger_yaw,
)
from dlam.keys import ACTION_KEY, STATE_KEY, SUCCESS_KEY

# end effector pointing down with its y axis (the fingers' closing axis) along -y: the reset
# pose of robosuite's Panda; axis-angle pi about x
DOWN = [math.pi, 0.0, 0.0]
OPEN, CLOSED = [0.04, -0.04], [0.021, -0.021]
CUBE = [0.0, 0.0, 0.82]
IDENTITY = [0.0, 0.0, 0.0, 1.0]


# Stack: cubeB 10 cm along +x from cubeA (CUBE); cubeA rests on it 4.5 cm higher
CUBE_B = [0.1, 0.0, 0.825]
STACK_HEIGHT = 0.045
# PickPlaceCan: the can's resting position in its bin
CAN_GOAL = [0.2, 0.4, 0.86]


def observation(eef: list[float], fingers: list[float], cube_quat: list[float] = IDENTITY):
    state = torch.tensor([*eef, *DOWN, *fingers])
    object_state = torch.tensor([*CUBE, *cube_quat, 0.0, 0.0, 0.0])
    return state, object_state


def stack_observation(eef: list[float], fingers: list[float], cube_a: list[float] = CUBE):
    """``state [8]`` and Stack's ``object_state [23]`` (cubeA, cubeB; relative vectors 0)."""
    state = torch.tensor([*eef, *DOWN, *fingers])
    object_state = torch.tensor([*cube_a, *IDENTITY, *CUBE_B, *IDENTITY, *[0.0] * 9])
    return state, object_state


def can_observation(eef: list[float], fingers: list[float], can: list[float]):
    """``state [8]`` and PickPlaceCan's ``object_state [14]`` (can pose; relative pose 0)."""
    state = torch.tensor([*eef, *DOWN, *fingers])
    object_state = torch.tensor([*can, *IDENTITY, *[0.0] * 7])
    return state, object_state


class TestWaypointGains:
    def test_defaults_are_positive_floats(self) -> None:
        gains = LiftGains(gain=10)
        assert isinstance(gains.gain, float) and gains.closed_width == 0.047
        assert PickPlaceCanGains().closed_width == 0.057 and PlaceGains().closed_width == 0.047

    def test_rejects_non_positive(self) -> None:
        with pytest.raises(ValueError, match="rotation_gain must be positive, got -1"):
            WaypointGains(rotation_gain=-1.0)

    def test_unknown_override_lists_the_fields(self) -> None:
        with pytest.raises(TypeError, match="LiftGains has no field 'carry_height'.*'hover'"):
            LiftExpertPolicy(carry_height=0.1)

    def test_gains_object_equals_keyword_overrides(self) -> None:
        state, object_state = observation([0.05, 0.02, 0.95], OPEN)
        td = TensorDict({STATE_KEY: state, OBJECT_STATE_KEY: object_state}, [])
        by_object = LiftExpertPolicy(LiftGains(hover=0.1, gain=7.0))
        by_keyword = LiftExpertPolicy(hover=0.1, gain=7.0)
        assert by_object.gains == by_keyword.gains
        assert torch.equal(by_object(td.clone())[ACTION_KEY], by_keyword(td.clone())[ACTION_KEY])

    def test_experts_default_gains(self) -> None:
        assert LiftExpertPolicy().gains == LiftGains()
        assert StackExpertPolicy(stack_height=STACK_HEIGHT).gains == PlaceGains()
        can = PickPlaceCanExpertPolicy(goal=CAN_GOAL, carry_height=0.3)
        assert can.gains == PickPlaceCanGains(carry_height=0.3)

    def test_former_module_paths(self) -> None:
        import dlam.envs.experts.robosuite as robosuite_experts
        import dlam.envs.robosuite_expert_success as former_success
        import dlam.envs.robosuite_experts as former
        from dlam.envs.experts import robosuite_success

        for name in former.__all__:
            assert getattr(former, name) is getattr(dlam.envs.experts, name)
        assert former.StackExpertPolicy is robosuite_experts.StackExpertPolicy
        assert former_success.make_expert is robosuite_success.make_expert


class TestLiftExpertPolicy:
    @pytest.mark.parametrize(
        ("eef", "fingers", "phase"),
        [
            ([0.1, 0.0, 1.0], OPEN, 0),  # far: approach
            ([0.0, 0.0, 1.0], OPEN, 1),  # above and aligned: descend
            ([0.0, 0.0, 0.825], OPEN, 2),  # at the cube, open: grasp
            ([0.0, 0.0, 0.825], CLOSED, 3),  # at the cube, closed on it: lift
        ],
    )
    def test_phases(self, eef: list[float], fingers: list[float], phase: int) -> None:
        state, object_state = observation(eef, fingers)
        assert LiftExpertPolicy().phase(state, object_state).item() == phase

    def test_turns_before_descending(self) -> None:
        half_turn = [0.0, 0.0, math.sin(math.pi / 8), math.cos(math.pi / 8)]  # cube yaw 45°
        state, object_state = observation([0.0, 0.0, 1.0], OPEN, half_turn)
        assert cube_yaw(object_state).item() == pytest.approx(math.pi / 4)
        assert finger_yaw(state).item() == pytest.approx(-math.pi / 2, abs=1e-6)
        policy = LiftExpertPolicy()
        assert policy.phase(state, object_state).item() == 0
        td = policy(TensorDict({STATE_KEY: state, OBJECT_STATE_KEY: object_state}))
        assert td[ACTION_KEY][5].abs().item() > 0.5  # turning about z

    def test_batched_actions(self) -> None:
        pairs = [observation([0.1 * i, 0.0, 1.0], OPEN) for i in range(3)]
        states, objects = [pair[0] for pair in pairs], [pair[1] for pair in pairs]
        td = TensorDict(
            {STATE_KEY: torch.stack(states), OBJECT_STATE_KEY: torch.stack(objects)}, [3]
        )
        action = LiftExpertPolicy()(td)[ACTION_KEY]
        assert action.shape == (3, 7) and action.dtype == torch.float32
        assert action.abs().max() <= 1.0
        assert (action[:, -1] == -1).all()  # open while approaching

    def test_bad_parameter(self) -> None:
        with pytest.raises(ValueError, match="gain must be positive"):
            LiftExpertPolicy(gain=0.0)


class TestStackExpertPolicy:
    # "held": cubeA at the gripper and the fingers closed
    @pytest.mark.parametrize(
        ("eef", "fingers", "cube_a", "phase"),
        [
            ([0.0, 0.0, 1.0], OPEN, CUBE, StackExpertPolicy.DESCEND),  # above, turned
            ([0.0, 0.0, 0.825], CLOSED, CUBE, StackExpertPolicy.LIFT),  # held, low
            # held, near the carry height over cubeB (0.825 + 0.045 + 0.05): carry
            ([0.0, 0.0, 0.91], CLOSED, [0.0, 0.0, 0.91], StackExpertPolicy.CARRY),
            # held over cubeB: lower
            ([0.1, 0.0, 0.92], CLOSED, [0.1, 0.0, 0.92], StackExpertPolicy.LOWER),
            # on cubeB, closed: release; open: retreat
            ([0.1, 0.0, 0.875], CLOSED, [0.1, 0.0, 0.875], StackExpertPolicy.RELEASE),
            ([0.1, 0.0, 0.875], OPEN, [0.1, 0.0, 0.875], StackExpertPolicy.RETREAT),
        ],
    )
    def test_phases(
        self, eef: list[float], fingers: list[float], cube_a: list[float], phase: int
    ) -> None:
        state, object_state = stack_observation(eef, fingers, cube_a)
        policy = StackExpertPolicy(stack_height=STACK_HEIGHT)
        assert policy.phase(state, object_state).item() == phase

    def test_actions(self) -> None:
        policy = StackExpertPolicy(stack_height=STACK_HEIGHT)
        carry = stack_observation([0.0, 0.0, 0.91], CLOSED, [0.0, 0.0, 0.91])
        lower = stack_observation([0.1, 0.0, 0.92], CLOSED, [0.1, 0.0, 0.92])
        release = stack_observation([0.1, 0.0, 0.875], CLOSED, [0.1, 0.0, 0.875])
        td = TensorDict(
            {
                STATE_KEY: torch.stack([carry[0], lower[0], release[0]]),
                OBJECT_STATE_KEY: torch.stack([carry[1], lower[1], release[1]]),
            },
            [3],
        )
        action = policy(td)[ACTION_KEY]
        assert action.shape == (3, 7) and action.dtype == torch.float32
        assert action[0, 0] > 0.5 and action[0, -1] == 1  # carry: towards cubeB (+x), closed
        assert action[1, 2] < -0.2 and action[1, -1] == 1  # lower: down, closed
        assert action[2, -1] == -1  # release: open

    def test_fingers_avoid_cube_b(self) -> None:
        # cubeB along +x: the fingers close along y (the pair of sides facing away from it)
        state, object_state = stack_observation([0.0, 0.0, 1.0], OPEN)
        policy = StackExpertPolicy(stack_height=STACK_HEIGHT)
        assert policy.yaw_error(state, object_state).abs().item() == pytest.approx(0, abs=1e-6)
        # fingers closing along x (towards cubeB): turn by 90 degrees, no descent
        state[3:6] = torch.tensor([math.pi / math.sqrt(2), math.pi / math.sqrt(2), 0.0])
        assert finger_yaw(state).abs().item() == pytest.approx(0, abs=1e-6)
        assert policy.yaw_error(state, object_state).abs().item() == pytest.approx(math.pi / 2)
        assert policy.phase(state, object_state).item() == StackExpertPolicy.APPROACH

    def test_bad_parameter(self) -> None:
        with pytest.raises(ValueError, match="stack_height must be positive"):
            StackExpertPolicy(stack_height=0.0)
        with pytest.raises(ValueError, match="place_tolerance must be positive"):
            StackExpertPolicy(stack_height=STACK_HEIGHT, place_tolerance=-1.0)


class TestPickPlaceCanExpertPolicy:
    @pytest.mark.parametrize(
        ("eef", "fingers", "can", "phase"),
        [
            # above the can, any yaw: descend
            ([0.0, 0.0, 1.0], OPEN, [0.0, 0.0, 0.86], PickPlaceCanExpertPolicy.DESCEND),
            # held (5 cm can: closed below 0.057) and high: carry
            ([0.0, 0.0, 1.05], [0.025, -0.025], [0.0, 0.0, 1.05], PickPlaceCanExpertPolicy.CARRY),
            # held, 3 cm off the goal: lower
            ([0.2, 0.37, 1.06], [0.025, -0.025], [0.2, 0.37, 1.06], PickPlaceCanExpertPolicy.LOWER),
            # released in the bin, open: retreat
            ([0.2, 0.4, 0.96], OPEN, CAN_GOAL, PickPlaceCanExpertPolicy.RETREAT),
        ],
    )
    def test_phases(
        self, eef: list[float], fingers: list[float], can: list[float], phase: int
    ) -> None:
        state, object_state = can_observation(eef, fingers, can)
        assert PickPlaceCanExpertPolicy(goal=CAN_GOAL).phase(state, object_state).item() == phase

    def test_no_turn(self) -> None:
        state, object_state = can_observation([0.1, 0.0, 1.0], OPEN, [0.0, 0.0, 0.86])
        td = TensorDict({STATE_KEY: state, OBJECT_STATE_KEY: object_state})
        action = PickPlaceCanExpertPolicy(goal=CAN_GOAL)(td)[ACTION_KEY]
        assert (action[3:6] == 0).all() and action[-1] == -1

    def test_bad_goal(self) -> None:
        with pytest.raises(ValueError, match="goal must be 3 numbers"):
            PickPlaceCanExpertPolicy(goal=[0.0, 0.0])


@pytest.mark.mujoco
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_lifts_the_cube(seed: int) -> None:
    pytest.importorskip("robosuite")
    from dlam.envs import make_robosuite_env

    env = make_robosuite_env("Lift", cameras=[], max_episode_steps=120, seed=seed)
    try:
        rollout = env.rollout(120, LiftExpertPolicy())
        assert rollout["next", SUCCESS_KEY].any()
        # the cube stays up: the last ten steps are successful
        assert rollout["next", SUCCESS_KEY][-10:].all()
    finally:
        env.close()


@pytest.mark.mujoco
@pytest.mark.parametrize(
    ("task", "expert", "steps"),
    [("Stack", StackExpertPolicy, 150), ("PickPlaceCan", PickPlaceCanExpertPolicy, 200)],
)
@pytest.mark.parametrize("seed", [0, 1])
def test_places_the_object(task: str, expert: type, steps: int, seed: int) -> None:
    pytest.importorskip("robosuite")
    from dlam.envs import make_robosuite_env

    env = make_robosuite_env(task, cameras=[], max_episode_steps=steps, seed=seed)
    try:
        rollout = env.rollout(steps, expert.from_env(env))
        assert rollout["next", SUCCESS_KEY].any()
        # the object stays placed, the gripper away from it: the last ten steps succeed
        assert rollout["next", SUCCESS_KEY][-10:].all()
    finally:
        env.close()


@pytest.mark.mujoco
def test_from_env_reads_the_goals() -> None:
    pytest.importorskip("robosuite")
    from dlam.envs import make_robosuite_env

    stack = make_robosuite_env("Stack", cameras=[], max_episode_steps=10)
    can = make_robosuite_env("PickPlaceCan", cameras=[], max_episode_steps=10)
    try:
        # robosuite 1.4: cubes of half sizes 0.025 (cubeB) and 0.02 (cubeA); the can's
        # compartment centre (bin2_pos + bin_size / 4) at its resting height
        assert StackExpertPolicy.from_env(stack).stack_height == pytest.approx(0.045)
        goal = PickPlaceCanExpertPolicy.from_env(can).goal_position
        torch.testing.assert_close(goal, torch.tensor([0.1975, 0.4025, 0.86]))
        with pytest.raises(ValueError, match="Expected a 'Stack' RobosuiteTaskEnv"):
            StackExpertPolicy.from_env(can)
    finally:
        stack.close()
        can.close()
