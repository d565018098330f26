"""Waypoint scripted experts for robosuite Lift, Stack and PickPlaceCan (privileged poses).

The experts are stateless: their phase follows from the observation alone, so they work under
``env.rollout``, collectors and batched envs without per-episode memory. Shared pieces:
:func:`grasp_phase` (approach, descend, grasp, held) and the waypoint control of
:mod:`dlam.envs.experts.waypoint`. :class:`LiftExpertPolicy` lifts what it holds;
:class:`StackExpertPolicy` and :class:`PickPlaceCanExpertPolicy` are
:class:`PlaceExpertPolicy` experts that also carry the object to a goal, lower and release it.
Their gains and tolerances are :class:`LiftGains`, :class:`PlaceGains` and
:class:`PickPlaceCanGains` (all :class:`~dlam.envs.experts.waypoint.WaypointGains`).

:mod:`dlam.envs.experts.robosuite_success` measures their success rates.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase
from tensordict.utils import NestedKey

from dlam.envs.experts.waypoint import (
    WaypointGains,
    approach_target,
    check_positive,
    finger_width,
    finger_yaw,
    waypoint_action,
    wrap_angle,
    yaw_action,
)
from dlam.envs.robosuite import OBJECT_STATE_KEY, RobosuiteTaskEnv
from dlam.keys import ACTION_KEY, STATE_KEY

__all__ = [
    "LiftExpertPolicy",
    "LiftGains",
    "PickPlaceCanExpertPolicy",
    "PickPlaceCanGains",
    "PlaceExpertPolicy",
    "PlaceGains",
    "RobosuiteExpert",
    "StackExpertPolicy",
    "cube_yaw",
    "grasp_phase",
]


def cube_yaw(object_state: torch.Tensor) -> torch.Tensor:
    """Yaw ``[*B]`` (radians) of the cube's x axis from its ``(x, y, z, w)`` quaternion.

    Args:
        object_state: ``[*B, >=7]``, position ``[..., 0:3]`` and quaternion ``[..., 3:7]``.
    """
    x, y, z, w = object_state[..., 3:7].unbind(-1)
    return torch.atan2(2 * (x * y + z * w), 1 - 2 * (y * y + z * z))


def _yaw_error(state: torch.Tensor, object_state: torch.Tensor) -> torch.Tensor:
    """Fingers-to-cube-face yaw error in ``[-pi/4, pi/4)`` (a cube repeats every 90 degrees)."""
    return wrap_angle(cube_yaw(object_state) - finger_yaw(state), torch.pi / 2)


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
    held = (distance < 2 * grasp_tolerance) & (finger_width(state) < closed_width)
    phase = torch.zeros(state.shape[:-1], dtype=torch.int64, device=state.device)
    phase[above] = 1
    phase[distance < grasp_tolerance] = 2
    phase[held] = 3
    return phase


def _check_task(env: RobosuiteTaskEnv, task: str) -> None:
    if getattr(env, "task", None) != task:
        raise ValueError(f"Expected a {task!r} RobosuiteTaskEnv, got {env!r}.")


@dataclass(frozen=True)
class LiftGains(WaypointGains):
    """:class:`~dlam.envs.experts.waypoint.WaypointGains` of :class:`LiftExpertPolicy`.

    Attributes:
        closed_width: finger opening (sum of the two finger positions' magnitudes) below
            which the object counts as held. Defaults to ``0.047`` (a 4 cm cube).
    """

    closed_width: float = 0.047


@dataclass(frozen=True)
class PlaceGains(LiftGains):
    """:class:`LiftGains` plus the carry, place and release tolerances of
    :class:`PlaceExpertPolicy` (the hover height is also the retreat height).

    Attributes:
        carry_height: height of the object above its goal while carried. Defaults to
            ``0.05``.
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
    """

    carry_height: float = 0.05
    lift_tolerance: float = 0.02
    place_tolerance: float = 0.01
    placed_tolerance: float = 0.02
    release_height: float = 0.01
    open_width: float = 0.07


@dataclass(frozen=True)
class PickPlaceCanGains(PlaceGains):
    """:class:`PlaceGains` with the defaults of :class:`PickPlaceCanExpertPolicy`:
    ``carry_height=0.2`` and ``lift_tolerance=0.05`` (the can's bottom clears the 10 cm bin
    walls), ``closed_width=0.057`` (the can is 5 cm wide), ``place_tolerance=0.04``,
    ``placed_tolerance=0.06`` (the compartment is 19.5 x 24.5 cm) and ``release_height=0.07``
    (the can drops from inside the walls: the compartment's centre is at the edge of the
    Panda's reach, and the lower the gripper the further from the goal it stalls).
    """

    closed_width: float = 0.057
    carry_height: float = 0.2
    lift_tolerance: float = 0.05
    place_tolerance: float = 0.04
    placed_tolerance: float = 0.06
    release_height: float = 0.07


class RobosuiteExpert(TensorDictModuleBase):
    """The base of the robosuite experts: reads ``("observation", "state")`` and
    ``("observation", "object_state")``, writes the action, and holds its gains.

    Args:
        gains: the gains and tolerances. Defaults to :attr:`default_gains` ``()``.

    Keyword Args:
        state_key, object_key: the input keys. Default to ``("observation", "state")`` and
            ``("observation", "object_state")``.
        out_key: the action key. Defaults to ``"action"``.
        **overrides: fields of :attr:`default_gains` replacing those of ``gains`` (e.g.
            ``hover=0.1``).

    Raises:
        ValueError: on a non-positive gain or tolerance.
        TypeError: on an override that is not a field of the gains.
    """

    #: The gains class (and its defaults) of the expert.
    default_gains: type[LiftGains] = LiftGains

    def __init__(
        self,
        gains: LiftGains | None = None,
        *,
        state_key: NestedKey = STATE_KEY,
        object_key: NestedKey = OBJECT_STATE_KEY,
        out_key: NestedKey = ACTION_KEY,
        **overrides: float,
    ) -> None:
        super().__init__()
        self.gains = self.default_gains.resolve(gains, overrides)
        self.in_keys = [state_key, object_key]
        self.out_keys = [out_key]


class LiftExpertPolicy(RobosuiteExpert):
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

    Args, keyword arguments and errors are those of :class:`RobosuiteExpert`; the gains are
    :class:`LiftGains` (``hover`` is also the lift distance).

    Examples:
        >>> env = make_robosuite_env("Lift", cameras=[], max_episode_steps=150)
        >>> env.rollout(150, LiftExpertPolicy())["next", "success"].any()
        tensor(True)
    """

    default_gains = LiftGains

    def phase(self, state: torch.Tensor, object_state: torch.Tensor) -> torch.Tensor:
        """The phase of every batch element: 0 approach, 1 descend, 2 grasp, 3 lift.

        Args:
            state: ``[*B, 8]``. object_state: ``[*B, >=7]``.

        Returns:
            ``int64 [*B]``.
        """
        gains = self.gains
        return grasp_phase(
            state, object_state[..., :3], _yaw_error(state, object_state),
            xy_tolerance=gains.xy_tolerance, yaw_tolerance=gains.yaw_tolerance,
            grasp_tolerance=gains.grasp_tolerance, closed_width=gains.closed_width,
        )  # fmt: skip

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        state = tensordict.get(self.in_keys[0]).float()
        object_state = tensordict.get(self.in_keys[1]).float()
        gains = self.gains
        eef, cube = state[..., :3], object_state[..., :3]
        phase = self.phase(state, object_state)
        up = torch.zeros_like(cube)
        up[..., 2] = gains.hover
        target = torch.where((phase == 0)[..., None], approach_target(eef, cube, gains.hover), cube)
        target = torch.where((phase == 2)[..., None], eef, target)
        target = torch.where((phase == 3)[..., None], eef + up, target)
        yaw_error = _yaw_error(state, object_state)
        turn = yaw_action(yaw_error, phase <= 1, rotation_gain=gains.rotation_gain)
        action = waypoint_action(eef, target, turn, phase >= 2, gain=gains.gain)
        tensordict.set(self.out_keys[0], action)
        return tensordict

    def extra_repr(self) -> str:
        return f"hover={self.gains.hover}, gain={self.gains.gain}"


class PlaceExpertPolicy(RobosuiteExpert):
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

    Args, keyword arguments and errors are those of :class:`RobosuiteExpert`; the gains are
    :class:`PlaceGains` (``hover`` is also the retreat height).
    """

    APPROACH, DESCEND, GRASP, LIFT, CARRY, LOWER, RELEASE, RETREAT = range(8)
    default_gains = PlaceGains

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
        gains = self.gains
        position = self.object_position(object_state)
        phase = grasp_phase(
            state,
            position,
            self.yaw_error(state, object_state),
            xy_tolerance=gains.xy_tolerance,
            yaw_tolerance=gains.yaw_tolerance,
            grasp_tolerance=gains.grasp_tolerance,
            closed_width=gains.closed_width,
        )
        offset = self.goal(object_state) - position
        over_goal = offset[..., :2].norm(dim=-1) < gains.place_tolerance
        high = offset[..., 2] + gains.carry_height < gains.lift_tolerance
        held = phase == self.LIFT
        phase[held & high] = self.CARRY
        phase[held & over_goal] = self.LOWER
        on_goal = offset[..., :2].norm(dim=-1) < gains.placed_tolerance
        placed = on_goal & (-offset[..., 2] < gains.release_height)
        opened = finger_width(state) >= gains.open_width
        phase[placed] = self.RELEASE
        phase[placed & opened] = self.RETREAT
        return phase

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        gains = self.gains
        state = tensordict.get(self.in_keys[0]).float()
        object_state = tensordict.get(self.in_keys[1]).float()
        eef, position = state[..., :3], self.object_position(object_state)
        phase = self.phase(state, object_state)
        offset = self.goal(object_state) - position  # moving eef by it moves a held object
        carry = offset.clone()
        carry[..., 2] += gains.carry_height
        lift = torch.zeros_like(carry)
        lift[..., 2] = carry[..., 2]
        hover = approach_target(eef, position, gains.hover)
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
            turn = yaw_action(yaw_error, phase <= self.DESCEND, rotation_gain=gains.rotation_gain)
        close = (phase >= self.GRASP) & (phase <= self.LOWER)
        action = waypoint_action(eef, target, turn, close, gain=gains.gain)
        tensordict.set(self.out_keys[0], action)
        return tensordict

    def extra_repr(self) -> str:
        gains = self.gains
        return f"hover={gains.hover}, carry_height={gains.carry_height}, gain={gains.gain}"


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
        **kwargs: the arguments of :class:`PlaceExpertPolicy` (``gains``, keys, overrides).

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
        check_positive(stack_height=stack_height)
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
        return wrap_angle(axis - finger_yaw(state), torch.pi)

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
        **kwargs: the arguments of :class:`PlaceExpertPolicy` (``gains``, keys, overrides);
            the default gains are :class:`PickPlaceCanGains`.

    Raises:
        ValueError: on a non-positive parameter or a ``goal`` that is not 3 numbers.

    Examples:
        >>> env = make_robosuite_env("PickPlaceCan", cameras=[], max_episode_steps=300)
        >>> policy = PickPlaceCanExpertPolicy.from_env(env)
        >>> env.rollout(300, policy)["next", "success"].any()
        tensor(True)
    """

    default_gains = PickPlaceCanGains

    def __init__(self, *, goal: Sequence[float] | torch.Tensor, **kwargs: Any) -> None:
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
