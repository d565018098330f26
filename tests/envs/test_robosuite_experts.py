"""The scripted Lift expert: phases on hand-made observations, success in the simulator."""

from __future__ import annotations

import math

import pytest
import torch
from tensordict import TensorDict

from dlam.envs import OBJECT_STATE_KEY, LiftExpertPolicy
from dlam.envs.robosuite_experts import cube_yaw, finger_yaw
from dlam.keys import ACTION_KEY, STATE_KEY, SUCCESS_KEY

# end effector pointing down with its y axis (the fingers' closing axis) along -y: the reset
# pose of robosuite's Panda; axis-angle pi about x
DOWN = [math.pi, 0.0, 0.0]
OPEN, CLOSED = [0.04, -0.04], [0.021, -0.021]
CUBE = [0.0, 0.0, 0.82]
IDENTITY = [0.0, 0.0, 0.0, 1.0]


def observation(eef: list[float], fingers: list[float], cube_quat: list[float] = IDENTITY):
    state = torch.tensor([*eef, *DOWN, *fingers])
    object_state = torch.tensor([*CUBE, *cube_quat, 0.0, 0.0, 0.0])
    return state, object_state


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
