"""Waypoint scripted experts for robosuite Lift, Stack and PickPlaceCan (privileged poses).

The experts are stateless: their phase follows from the observation alone, so they work under
``env.rollout``, collectors and batched envs without per-episode memory. Shared pieces:
:func:`grasp_phase` (approach, descend, grasp, held) and :func:`waypoint_action` (the
proportional move towards a target). :class:`LiftExpertPolicy` lifts what it holds;
:class:`StackExpertPolicy` and :class:`PickPlaceCanExpertPolicy` are
:class:`PlaceExpertPolicy` experts that also carry the object to a goal, lower and release it.

:mod:`dlam.envs.robosuite_expert_success` measures their success rates.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase
from tensordict.utils import NestedKey

from dlam.envs.robosuite import OBJECT_STATE_KEY, RobosuiteTaskEnv
from dlam.keys import ACTION_KEY, STATE_KEY

__all__ = [
    "LiftExpertPolicy",
    "PickPlaceCanExpertPolicy",
    "PlaceExpertPolicy",
    "StackExpertPolicy",
    "approach_target",
    "cube_yaw",
    "finger_yaw",
    "grasp_phase",
    "waypoint_action",
]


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
    """Yaw ``[*B]`` (radians) of the cube's x axis from its ``(x, y, z, w)`` quaternion.

    Args:
        object_state: ``[*B, >=7]``, position ``[..., 0:3]`` and quaternion ``[..., 3:7]``.
    """
    x, y, z, w = object_state[..., 3:7].unbind(-1)
    return torch.atan2(2 * (x * y + z * w), 1 - 2 * (y * y + z * z))


def _wrap(angle: torch.Tensor, period: float) -> torch.Tensor:
    """``angle`` wrapped into ``[-period / 2, period / 2)``."""
    return torch.remainder(angle + period / 2, period) - period / 2


def _yaw_error(state: torch.Tensor, object_state: torch.Tensor) -> torch.Tensor:
    """Fingers-to-cube-face yaw error in ``[-pi/4, pi/4)`` (a cube repeats every 90 degrees)."""
    return _wrap(cube_yaw(object_state) - finger_yaw(state), torch.pi / 2)


def _finger_width(state: torch.Tensor) -> torch.Tensor:
    """Finger opening ``[*B]``: the two finger positions' magnitudes, summed (open: 0.08)."""
    return state[..., 6].abs() + state[..., 7].abs()


def grasp_phase(
    state: torch.Tensor,
    position: torch.Tensor,
    yaw_error: torch.Tensor | None,
    *,
    xy_tolerance: float,
    yaw_tolerance: float,
    grasp_tolerance: float,
    closed_width: float,
) -> torch.Tensor:
    """The grasping phase of every batch element: 0 approach, 1 descend, 2 grasp, 3 held.

    *descend* once the gripper is above the object (horizontal error below ``xy_tolerance``)
    and turned (``|yaw_error|`` below ``yaw_tolerance``); *grasp* at the object (3-d error
    below ``grasp_tolerance``); *held* once the fingers are closed on it (opening below
    ``closed_width``, object within twice ``grasp_tolerance``: a held object lags a moving
    gripper a little).

    Args:
        state: ``[*B, 8]`` eef position, axis-angle, finger positions.
        position: ``[*B, 3]`` the object's grasp point.
        yaw_error: ``[*B]`` fingers-to-object yaw error (radians), or ``None`` for an object
            that any yaw grasps (a can).

    Keyword Args:
        xy_tolerance, yaw_tolerance, grasp_tolerance, closed_width: as above (metres,
            radians).

    Returns:
        ``int64 [*B]``.
    """
    error = position - state[..., :3]
    distance = error.norm(dim=-1)
    above = error[..., :2].norm(dim=-1) < xy_tolerance
    if yaw_error is not None:
        above &= yaw_error.abs() < yaw_tolerance
    held = (distance < 2 * grasp_tolerance) & (_finger_width(state) < closed_width)
    phase = torch.zeros(state.shape[:-1], dtype=torch.int64, device=state.device)
    phase[above] = 1
    phase[distance < grasp_tolerance] = 2
    phase[held] = 3
    return phase


def approach_target(eef: torch.Tensor, position: torch.Tensor, hover: float) -> torch.Tensor:
    """Approach waypoint ``[*B, 3]``: ``hover`` metres over ``position``, or the eef's height
    if higher (a drift out of the descend tolerance corrects sideways instead of climbing).

    Args:
        eef: ``[*B, 3]``. position: ``[*B, 3]``.
    """
    target = position.clone()
    target[..., 2] = torch.maximum(position[..., 2] + hover, eef[..., 2])
    return target


def waypoint_action(
    eef: torch.Tensor,
    target: torch.Tensor,
    turn: torch.Tensor,
    close: torch.Tensor,
    *,
    gain: float,
) -> torch.Tensor:
    """OSC_POSE action ``float32 [*B, 7]`` moving towards ``target``.

    Position ``clip(gain * (target - eef), -1, 1)`` (OSC_POSE moves at most 5 cm per unit
    action), rotation ``(0, 0, turn)``, gripper ``+1`` (close) where ``close`` else ``-1``.

    Args:
        eef: ``[*B, 3]``. target: ``[*B, 3]``. turn: ``[*B]`` yaw action in ``[-1, 1]``.
        close: ``bool [*B]``.

    Keyword Args:
        gain: metres to action units.
    """
    move = (gain * (target - eef)).clamp(-1.0, 1.0)
    rotate = torch.zeros_like(move)
    rotate[..., 2] = turn
    grip = torch.where(close, 1.0, -1.0).to(move.dtype)[..., None]
    return torch.cat([move, rotate, grip], dim=-1).to(torch.float32)


def _check_task(env: RobosuiteTaskEnv, task: str) -> None:
    if getattr(env, "task", None) != task:
        raise ValueError(f"Expected a {task!r} RobosuiteTaskEnv, got {env!r}.")


def _check_positive(**values: float | None) -> None:
    for name, value in values.items():
        if value is not None and value <= 0:
            raise ValueError(f"{name} must be positive, got {value}.")


class LiftExpertPolicy(TensorDictModuleBase):
    """Approach, grasp and lift for :class:`~dlam.envs.robosuite.RobosuiteTaskEnv` ``"Lift"``.

    Phases, chosen from the observation at every step (:func:`grasp_phase`):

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
        _check_positive(
            hover=hover, gain=gain, rotation_gain=rotation_gain, xy_tolerance=xy_tolerance,
            yaw_tolerance=yaw_tolerance, grasp_tolerance=grasp_tolerance,
            closed_width=closed_width,
        )  # fmt: skip
        self.hover, self.gain, self.rotation_gain = float(hover), float(gain), float(rotation_gain)
        self.yaw_tolerance = float(yaw_tolerance)
        self.xy_tolerance, self.grasp_tolerance = float(xy_tolerance), float(grasp_tolerance)
        self.closed_width = float(closed_width)
        self.in_keys = [state_key, object_key]
        self.out_keys = [out_key]

    def phase(self, state: torch.Tensor, object_state: torch.Tensor) -> torch.Tensor:
        """The phase of every batch element: 0 approach, 1 descend, 2 grasp, 3 lift.

        Args:
            state: ``[*B, 8]``. object_state: ``[*B, >=7]``.

        Returns:
            ``int64 [*B]``.
        """
        return grasp_phase(
            state, object_state[..., :3], _yaw_error(state, object_state),
            xy_tolerance=self.xy_tolerance, yaw_tolerance=self.yaw_tolerance,
            grasp_tolerance=self.grasp_tolerance, closed_width=self.closed_width,
        )  # fmt: skip

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        state = tensordict.get(self.in_keys[0]).float()
        object_state = tensordict.get(self.in_keys[1]).float()
        eef, cube = state[..., :3], object_state[..., :3]
        phase = self.phase(state, object_state)
        up = torch.zeros_like(cube)
        up[..., 2] = self.hover
        target = torch.where((phase == 0)[..., None], approach_target(eef, cube, self.hover), cube)
        target = torch.where((phase == 2)[..., None], eef, target)
        target = torch.where((phase == 3)[..., None], eef + up, target)
        yaw = (self.rotation_gain * _yaw_error(state, object_state)).clamp(-1.0, 1.0)
        turn = torch.where(phase <= 1, yaw, 0.0)
        action = waypoint_action(eef, target, turn, phase >= 2, gain=self.gain)
        tensordict.set(self.out_keys[0], action)
        return tensordict

    def extra_repr(self) -> str:
        return f"hover={self.hover}, gain={self.gain}"


class PlaceExpertPolicy(TensorDictModuleBase):
    """Pick an object, carry it to a goal, lower and release it: the base of
    :class:`StackExpertPolicy` and :class:`PickPlaceCanExpertPolicy`.

    A subclass says where the object is (:meth:`object_position`), how far the fingers are
    turned from its sides (:meth:`yaw_error`, ``None`` for a round object) and where it
    should come to rest (:meth:`goal`, the object's position there). Phases, chosen from the
    observation at every step:

    0. *approach*, 1. *descend*, 2. *grasp*: as in :class:`LiftExpertPolicy`
       (:func:`grasp_phase`);
    3. *lift*: held, keep closing and move straight up until the object is within
       ``lift_tolerance`` of ``carry_height`` metres above the goal;
    4. *carry*: held and that high, move the object over the goal at that height;
    5. *lower*: held and over the goal (horizontal error below ``place_tolerance``), move the
       object down onto the goal;
    6. *release*: the object on the goal (horizontal error below ``placed_tolerance``) and
       less than ``release_height`` above it, held or not, the fingers less than
       ``open_width`` apart: open, still pushing the object towards the goal (an arm that
       stops pushing sags back);
    7. *retreat*: as 6 with the fingers open: move ``hover`` metres over the object, open.

    Phases 6-7 depend on the object's place only, so a placed object is never grasped again;
    one knocked off the goal is picked up again from phase 0.

    Keys (any batch shape ``*B``)::

        in:  ("observation", "state")          float [*B, 8]    eef pos [3], axis-angle [3],
                                                                 finger positions [2]
             ("observation", "object_state")   float [*B, D]    the task's object state
        out: action                            float32 [*B, 7]

    Keyword Args:
        hover: approach height above the object and retreat height, in metres. Defaults to
            ``0.08``.
        carry_height: height of the object above its goal while carried. Defaults to
            ``0.05``.
        gain: proportional gain from metres to action units. Defaults to ``10.0``.
        rotation_gain: gain from radians of yaw error to action units. Defaults to ``3.0``.
        xy_tolerance: horizontal error below which the gripper descends. Defaults to ``0.01``.
        yaw_tolerance: yaw error (radians) below which the gripper descends. Defaults to
            ``0.08``.
        grasp_tolerance: 3-d error below which the gripper closes. Defaults to ``0.012``.
        closed_width: finger opening below which the object counts as held. Defaults to
            ``0.047`` (a 4 cm cube).
        lift_tolerance: distance below the carry height from which the object is carried.
            Defaults to ``0.02``.
        place_tolerance: horizontal object-to-goal error below which the object is lowered.
            Defaults to ``0.01``.
        placed_tolerance: horizontal object-to-goal error below which a low object counts as
            placed (released, never grasped again). Defaults to ``0.02``.
        release_height: object height above its goal below which it is released. Defaults
            to ``0.01``.
        open_width: finger opening above which the released gripper retreats. Defaults to
            ``0.07``.

    Raises:
        ValueError: on a non-positive parameter.
    """

    APPROACH, DESCEND, GRASP, LIFT, CARRY, LOWER, RELEASE, RETREAT = range(8)

    def __init__(
        self,
        *,
        hover: float = 0.08,
        carry_height: float = 0.05,
        gain: float = 10.0,
        rotation_gain: float = 3.0,
        xy_tolerance: float = 0.01,
        yaw_tolerance: float = 0.08,
        grasp_tolerance: float = 0.012,
        closed_width: float = 0.047,
        lift_tolerance: float = 0.02,
        place_tolerance: float = 0.01,
        placed_tolerance: float = 0.02,
        release_height: float = 0.01,
        open_width: float = 0.07,
        state_key: NestedKey = STATE_KEY,
        object_key: NestedKey = OBJECT_STATE_KEY,
        out_key: NestedKey = ACTION_KEY,
    ) -> None:
        super().__init__()
        _check_positive(
            hover=hover,
            carry_height=carry_height,
            gain=gain,
            rotation_gain=rotation_gain,
            xy_tolerance=xy_tolerance,
            yaw_tolerance=yaw_tolerance,
            grasp_tolerance=grasp_tolerance,
            closed_width=closed_width,
            lift_tolerance=lift_tolerance,
            place_tolerance=place_tolerance,
            placed_tolerance=placed_tolerance,
            release_height=release_height,
            open_width=open_width,
        )
        self.hover, self.carry_height = float(hover), float(carry_height)
        self.gain, self.rotation_gain = float(gain), float(rotation_gain)
        self.xy_tolerance, self.yaw_tolerance = float(xy_tolerance), float(yaw_tolerance)
        self.grasp_tolerance, self.closed_width = float(grasp_tolerance), float(closed_width)
        self.lift_tolerance, self.place_tolerance = float(lift_tolerance), float(place_tolerance)
        self.placed_tolerance = float(placed_tolerance)
        self.release_height, self.open_width = float(release_height), float(open_width)
        self.in_keys = [state_key, object_key]
        self.out_keys = [out_key]

    def object_position(self, object_state: torch.Tensor) -> torch.Tensor:
        """The object's position (its grasp point) ``[*B, 3]`` from ``[*B, D]``."""
        return object_state[..., :3]

    def yaw_error(self, state: torch.Tensor, object_state: torch.Tensor) -> torch.Tensor | None:
        """Fingers-to-object yaw error ``[*B]`` in radians, or ``None`` (any yaw grasps)."""
        raise NotImplementedError

    def goal(self, object_state: torch.Tensor) -> torch.Tensor:
        """Where the object's position should come to rest, ``[*B, 3]``."""
        raise NotImplementedError

    def phase(self, state: torch.Tensor, object_state: torch.Tensor) -> torch.Tensor:
        """The phase of every batch element (:attr:`APPROACH` 0 ... :attr:`RETREAT` 7).

        Args:
            state: ``[*B, 8]``. object_state: ``[*B, D]``.

        Returns:
            ``int64 [*B]``.
        """
        position = self.object_position(object_state)
        phase = grasp_phase(
            state,
            position,
            self.yaw_error(state, object_state),
            xy_tolerance=self.xy_tolerance,
            yaw_tolerance=self.yaw_tolerance,
            grasp_tolerance=self.grasp_tolerance,
            closed_width=self.closed_width,
        )
        offset = self.goal(object_state) - position
        over_goal = offset[..., :2].norm(dim=-1) < self.place_tolerance
        high = offset[..., 2] + self.carry_height < self.lift_tolerance
        held = phase == self.LIFT
        phase[held & high] = self.CARRY
        phase[held & over_goal] = self.LOWER
        on_goal = offset[..., :2].norm(dim=-1) < self.placed_tolerance
        placed = on_goal & (-offset[..., 2] < self.release_height)
        opened = _finger_width(state) >= self.open_width
        phase[placed] = self.RELEASE
        phase[placed & opened] = self.RETREAT
        return phase

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        state = tensordict.get(self.in_keys[0]).float()
        object_state = tensordict.get(self.in_keys[1]).float()
        eef, position = state[..., :3], self.object_position(object_state)
        phase = self.phase(state, object_state)
        offset = self.goal(object_state) - position  # moving eef by it moves a held object
        carry = offset.clone()
        carry[..., 2] += self.carry_height
        lift = torch.zeros_like(carry)
        lift[..., 2] = carry[..., 2]
        hover = approach_target(eef, position, self.hover)
        targets = {
            self.APPROACH: hover,
            self.DESCEND: position,
            self.GRASP: eef,
            self.LIFT: eef + lift,
            self.CARRY: eef + carry,
            self.LOWER: eef + offset,
            self.RELEASE: eef + offset,  # an arm that stops pushing sags off the goal
            self.RETREAT: hover,
        }
        target = eef
        for name, value in targets.items():
            target = torch.where((phase == name)[..., None], value, target)
        yaw_error = self.yaw_error(state, object_state)
        turn = torch.zeros_like(phase, dtype=state.dtype)
        if yaw_error is not None:
            yaw = (self.rotation_gain * yaw_error).clamp(-1.0, 1.0)
            turn = torch.where(phase <= self.DESCEND, yaw, 0.0)
        close = (phase >= self.GRASP) & (phase <= self.LOWER)
        action = waypoint_action(eef, target, turn, close, gain=self.gain)
        tensordict.set(self.out_keys[0], action)
        return tensordict

    def extra_repr(self) -> str:
        return f"hover={self.hover}, carry_height={self.carry_height}, gain={self.gain}"


class StackExpertPolicy(PlaceExpertPolicy):
    """Pick cubeA and place it on cubeB for :class:`~dlam.envs.robosuite.RobosuiteTaskEnv`
    ``"Stack"`` (the phases of :class:`PlaceExpertPolicy`; the fingers turn to cubeA's sides
    away from cubeB, :meth:`yaw_error`).

    The goal is cubeB's position raised by ``stack_height`` (cubeB's half height plus
    cubeA's); :meth:`from_env` reads both from the simulator's cube models.

    Keys (any batch shape ``*B``)::

        in:  ("observation", "state")          float [*B, 8]    eef pos [3], axis-angle [3],
                                                                 finger positions [2]
             ("observation", "object_state")   float [*B, 23]   cubeA pos [3], quat [4],
                                                                 cubeB pos [3], quat [4], ...
        out: action                            float32 [*B, 7]

    Keyword Args:
        stack_height: cubeA's centre above cubeB's once stacked, in metres (robosuite 1.4:
            ``0.025 + 0.02``).
        **kwargs: keyword arguments of :class:`PlaceExpertPolicy`.

    Raises:
        ValueError: on a non-positive parameter.

    Examples:
        >>> env = make_robosuite_env("Stack", cameras=[], max_episode_steps=250)
        >>> policy = StackExpertPolicy.from_env(env)
        >>> env.rollout(250, policy)["next", "success"].any()
        tensor(True)
    """

    def __init__(self, *, stack_height: float, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        _check_positive(stack_height=stack_height)
        self.stack_height = float(stack_height)

    @classmethod
    def from_env(cls, env: RobosuiteTaskEnv, **kwargs: Any) -> StackExpertPolicy:
        """The expert for ``env`` (a ``"Stack"`` :class:`~dlam.envs.robosuite.RobosuiteTaskEnv`):
        ``stack_height`` from its cube models' top and bottom offsets.

        Keyword Args:
            **kwargs: keyword arguments of :class:`PlaceExpertPolicy`.

        Raises:
            ValueError: on an env of another task.
        """
        _check_task(env, "Stack")
        robosuite_env = env.robosuite_env
        stack_height = robosuite_env.cubeB.top_offset[2] - robosuite_env.cubeA.bottom_offset[2]
        return cls(stack_height=float(stack_height), **kwargs)

    def yaw_error(self, state: torch.Tensor, object_state: torch.Tensor) -> torch.Tensor:
        """Fingers-to-cubeA-face yaw error ``[*B]`` in ``[-pi/2, pi/2)``.

        Of cubeA's two pairs of sides, the fingers close on the pair whose axis is the more
        perpendicular to the direction of cubeB, so that no finger lands on cubeB (a
        neighbour as close as 8 cm along the closing axis stops the descent).
        """
        to_cube_b = object_state[..., 7:9] - object_state[..., 0:2]
        direction = torch.atan2(to_cube_b[..., 1], to_cube_b[..., 0])
        axis = cube_yaw(object_state[..., :7])
        other = axis + torch.pi / 2
        axis = torch.where(
            (other - direction).cos().abs() < (axis - direction).cos().abs(), other, axis
        )
        return _wrap(axis - finger_yaw(state), torch.pi)

    def goal(self, object_state: torch.Tensor) -> torch.Tensor:
        """cubeA's position on top of cubeB, ``[*B, 3]``."""
        goal = object_state[..., 7:10].clone()
        goal[..., 2] += self.stack_height
        return goal

    def extra_repr(self) -> str:
        return f"stack_height={self.stack_height}, {super().extra_repr()}"


class PickPlaceCanExpertPolicy(PlaceExpertPolicy):
    """Pick the can and place it in its bin for :class:`~dlam.envs.robosuite.RobosuiteTaskEnv`
    ``"PickPlaceCan"`` (the phases of :class:`PlaceExpertPolicy`; a can grasps at any yaw).

    The goal is a fixed position: the centre of the can's compartment of the target bin, at
    the can's resting height. robosuite defines it only in its task code
    (``PickPlace.target_bin_placements``, built from ``bin2_pos`` and the bin size), so
    :meth:`from_env` reads it from the env object.

    Keys (any batch shape ``*B``)::

        in:  ("observation", "state")          float [*B, 8]    eef pos [3], axis-angle [3],
                                                                 finger positions [2]
             ("observation", "object_state")   float [*B, 14]   can pos [3], quat [4],
                                                                 can-in-eef pos [3], quat [4]
        out: action                            float32 [*B, 7]

    Keyword Args:
        goal: the can's resting position ``[3]`` in the bin, in metres.
        **kwargs: keyword arguments of :class:`PlaceExpertPolicy`; the defaults differ:
            ``carry_height=0.2`` and ``lift_tolerance=0.05`` (the can's bottom clears the
            10 cm bin walls), ``closed_width=0.057`` (the can is 5 cm wide),
            ``place_tolerance=0.04``, ``placed_tolerance=0.06`` (the compartment is
            19.5 x 24.5 cm) and ``release_height=0.07`` (the can drops from inside the
            walls: the compartment's centre is at the edge of the Panda's reach, and the
            lower the gripper the further from the goal it stalls).

    Raises:
        ValueError: on a non-positive parameter or a ``goal`` that is not 3 numbers.

    Examples:
        >>> env = make_robosuite_env("PickPlaceCan", cameras=[], max_episode_steps=300)
        >>> policy = PickPlaceCanExpertPolicy.from_env(env)
        >>> env.rollout(300, policy)["next", "success"].any()
        tensor(True)
    """

    def __init__(self, *, goal: Sequence[float] | torch.Tensor, **kwargs: Any) -> None:
        kwargs.setdefault("carry_height", 0.2)
        kwargs.setdefault("lift_tolerance", 0.05)
        kwargs.setdefault("closed_width", 0.057)
        kwargs.setdefault("place_tolerance", 0.04)
        kwargs.setdefault("placed_tolerance", 0.06)
        kwargs.setdefault("release_height", 0.07)
        super().__init__(**kwargs)
        goal = torch.as_tensor(goal, dtype=torch.float32)
        if goal.shape != (3,):
            raise ValueError(f"goal must be 3 numbers, got shape {tuple(goal.shape)}.")
        self.register_buffer("goal_position", goal)

    @classmethod
    def from_env(cls, env: RobosuiteTaskEnv, **kwargs: Any) -> PickPlaceCanExpertPolicy:
        """The expert for ``env`` (a ``"PickPlaceCan"``
        :class:`~dlam.envs.robosuite.RobosuiteTaskEnv`): ``goal`` from robosuite's target bin
        placement of the can, raised by the can model's bottom offset (as robosuite's
        placement samplers rest objects).

        Keyword Args:
            **kwargs: keyword arguments of :class:`PlaceExpertPolicy`.

        Raises:
            ValueError: on an env of another task.
        """
        _check_task(env, "PickPlaceCan")
        robosuite_env = env.robosuite_env
        index = robosuite_env.object_id
        goal = (
            robosuite_env.target_bin_placements[index] - robosuite_env.objects[index].bottom_offset
        )
        return cls(goal=goal.tolist(), **kwargs)

    def yaw_error(self, state: torch.Tensor, object_state: torch.Tensor) -> None:
        """``None``: a can grasps at any yaw."""
        return None

    def goal(self, object_state: torch.Tensor) -> torch.Tensor:
        """The can's resting position in its bin, ``[*B, 3]``."""
        goal = self.goal_position.to(device=object_state.device, dtype=object_state.dtype)
        return goal.expand(*object_state.shape[:-1], 3)

    def extra_repr(self) -> str:
        return f"goal={self.goal_position.tolist()}, {super().extra_repr()}"
