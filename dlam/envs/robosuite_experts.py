"""A waypoint scripted expert for robosuite Lift, reading the privileged cube pose.

The expert is stateless: its phase follows from the observation alone, so it works under
``env.rollout``, collectors and batched envs without per-episode memory.
"""

from __future__ import annotations

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase
from tensordict.utils import NestedKey

from dlam.envs.robosuite import OBJECT_STATE_KEY
from dlam.keys import ACTION_KEY, STATE_KEY

__all__ = ["LiftExpertPolicy", "finger_yaw", "cube_yaw"]


def _axis_angle_to_matrix(axis_angle: torch.Tensor) -> torch.Tensor:
    """Rotation matrices ``[*B, 3, 3]`` of axis-angle vectors ``[*B, 3]`` (Rodrigues)."""
    angle = axis_angle.norm(dim=-1, keepdim=True).clamp_min(1e-12)
    x, y, z = (axis_angle / angle).unbind(-1)
    zero = torch.zeros_like(x)
    cross = torch.stack([zero, -z, y, z, zero, -x, -y, x, zero], dim=-1)
    cross = cross.reshape(*axis_angle.shape[:-1], 3, 3)
    angle = angle[..., None]
    eye = torch.eye(3, dtype=axis_angle.dtype, device=axis_angle.device)
    return eye + angle.sin() * cross + (1 - angle.cos()) * (cross @ cross)


def finger_yaw(state: torch.Tensor) -> torch.Tensor:
    """Yaw ``[*B]`` (radians) of the Panda fingers' closing axis: the end effector's y axis."""
    rotation = _axis_angle_to_matrix(state[..., 3:6])
    return torch.atan2(rotation[..., 1, 1], rotation[..., 0, 1])


def cube_yaw(object_state: torch.Tensor) -> torch.Tensor:
    """Yaw ``[*B]`` (radians) of the cube's x axis from its ``(x, y, z, w)`` quaternion."""
    x, y, z, w = object_state[..., 3:7].unbind(-1)
    return torch.atan2(2 * (x * y + z * w), 1 - 2 * (y * y + z * z))


def _yaw_error(state: torch.Tensor, object_state: torch.Tensor) -> torch.Tensor:
    """Fingers-to-cube-face yaw error in ``[-pi/4, pi/4)`` (a cube repeats every 90 degrees)."""
    quarter = torch.pi / 2
    error = cube_yaw(object_state) - finger_yaw(state)
    return torch.remainder(error + quarter / 2, quarter) - quarter / 2


class LiftExpertPolicy(TensorDictModuleBase):
    """Approach, grasp and lift for :class:`~dlam.envs.robosuite.RobosuiteTaskEnv` ``"Lift"``.

    Phases, chosen from the observation at every step:

    1. *approach*: gripper open, move over the cube, ``hover`` metres above it or higher,
       and turn the fingers to face the cube's sides;
    2. *descend*: once above the cube (horizontal error below ``xy_tolerance``) and turned
       (yaw error below ``yaw_tolerance``), move down to the cube centre, gripper open;
    3. *grasp*: at the cube (3-d error below ``grasp_tolerance``), hold still and close;
    4. *lift*: once the fingers are closed on the cube (opening below ``closed_width``,
       cube within twice ``grasp_tolerance``), keep closing and move up.

    Position actions are ``clip(gain * error, -1, 1)`` (OSC_POSE moves at most 5 cm per unit
    action); the yaw action is ``clip(rotation_gain * yaw error, -1, 1)`` in phases 1-2 and
    zero after, the other rotations are zero.

    Keys (any batch shape ``*B``)::

        in:  ("observation", "state")          float [*B, 8]    eef pos [3], axis-angle [3],
                                                                 finger positions [2]
             ("observation", "object_state")   float [*B, 10]   cube pos [3], quat [4], ...
        out: action                            float32 [*B, 7]

    Keyword Args:
        hover: approach height and lift distance above the cube, in metres. Defaults to
            ``0.08``.
        gain: proportional gain from metres to action units. Defaults to ``10.0``.
        rotation_gain: gain from radians of yaw error to action units. Defaults to ``3.0``.
        xy_tolerance: horizontal error below which the gripper descends. Defaults to ``0.01``.
        yaw_tolerance: yaw error (radians) below which the gripper descends. Defaults to
            ``0.08`` (4.6 degrees).
        grasp_tolerance: 3-d error below which the gripper closes. Defaults to ``0.012``.
        closed_width: finger opening (sum of the two finger positions' magnitudes) below
            which the cube counts as held. Defaults to ``0.047``.

    Raises:
        ValueError: on a non-positive parameter.

    Examples:
        >>> env = make_robosuite_env("Lift", cameras=[], max_episode_steps=150)
        >>> env.rollout(150, LiftExpertPolicy())["next", "success"].any()
        tensor(True)
    """

    def __init__(
        self,
        *,
        hover: float = 0.08,
        gain: float = 10.0,
        rotation_gain: float = 3.0,
        xy_tolerance: float = 0.01,
        yaw_tolerance: float = 0.08,
        grasp_tolerance: float = 0.012,
        closed_width: float = 0.047,
        state_key: NestedKey = STATE_KEY,
        object_key: NestedKey = OBJECT_STATE_KEY,
        out_key: NestedKey = ACTION_KEY,
    ) -> None:
        super().__init__()
        for name, value in (
            ("hover", hover), ("gain", gain), ("rotation_gain", rotation_gain),
            ("xy_tolerance", xy_tolerance), ("yaw_tolerance", yaw_tolerance),
            ("grasp_tolerance", grasp_tolerance), ("closed_width", closed_width),
        ):
            if value <= 0:
                raise ValueError(f"{name} must be positive, got {value}.")
        self.hover, self.gain, self.rotation_gain = float(hover), float(gain), float(rotation_gain)
        self.yaw_tolerance = float(yaw_tolerance)
        self.xy_tolerance, self.grasp_tolerance = float(xy_tolerance), float(grasp_tolerance)
        self.closed_width = float(closed_width)
        self.in_keys = [state_key, object_key]
        self.out_keys = [out_key]

    def phase(self, state: torch.Tensor, object_state: torch.Tensor) -> torch.Tensor:
        """The phase of every batch element: 0 approach, 1 descend, 2 grasp, 3 lift.

        Args:
            state: ``[*B, 8]``. object_state: ``[*B, >=3]``.

        Returns:
            ``int64 [*B]``.
        """
        eef, cube = state[..., :3], object_state[..., :3]
        width = state[..., 6].abs() + state[..., 7].abs()
        error = cube - eef
        at_cube = error.norm(dim=-1) < self.grasp_tolerance
        above = error[..., :2].norm(dim=-1) < self.xy_tolerance
        above &= _yaw_error(state, object_state).abs() < self.yaw_tolerance
        # a held cube lags the rising gripper a little: twice the grasp tolerance
        held = (error.norm(dim=-1) < 2 * self.grasp_tolerance) & (width < self.closed_width)
        phase = torch.zeros(state.shape[:-1], dtype=torch.int64, device=state.device)
        phase[above] = 1
        phase[at_cube] = 2
        phase[held] = 3
        return phase

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        state = tensordict.get(self.in_keys[0]).float()
        object_state = tensordict.get(self.in_keys[1]).float()
        eef, cube = state[..., :3], object_state[..., :3]
        phase = self.phase(state, object_state)
        up = torch.zeros_like(cube)
        up[..., 2] = self.hover
        # approach: over the cube, never lower than the current height (a drift out of the
        # descend tolerance corrects sideways instead of climbing back up)
        hover_target = cube + up
        hover_target[..., 2] = torch.maximum(hover_target[..., 2], eef[..., 2])
        target = torch.where((phase == 0)[..., None], hover_target, cube)
        target = torch.where((phase == 2)[..., None], eef, target)
        target = torch.where((phase == 3)[..., None], eef + up, target)
        move = (self.gain * (target - eef)).clamp(-1.0, 1.0)
        grip = torch.where(phase >= 2, 1.0, -1.0)[..., None]
        turn = torch.zeros_like(move)
        turn[..., 2] = torch.where(
            phase <= 1, (self.rotation_gain * _yaw_error(state, object_state)).clamp(-1.0, 1.0), 0.0
        )
        action = torch.cat([move, turn, grip], dim=-1)
        tensordict.set(self.out_keys[0], action.to(torch.float32))
        return tensordict

    def extra_repr(self) -> str:
        return f"hover={self.hover}, gain={self.gain}"
