"""A waypoint scripted expert for the pick-and-place tasks of LIBERO-Object and LIBERO-Spatial.

The expert reads the poses of the object, the target and the obstacles and whether the fingers
hold the object from the privileged keys of :class:`~dlam.envs.libero.LiberoTaskEnv`
(``privileged=True``) at every step; the task's goal and body shapes come from its
:class:`~dlam.envs.experts.libero_scene.PickPlaceScene`. Its gains and tolerances are
:class:`LiberoPickPlaceGains` (a :class:`~dlam.envs.experts.waypoint.WaypointGains`).

The expert is stateless: its phase follows from the observation alone, so it works under
``env.rollout``, collectors and batched envs without per-episode memory.

:mod:`dlam.envs.experts.libero_success` measures its success over fixed init states.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase
from tensordict.utils import NestedKey

from dlam.envs.experts.libero_scene import PickPlaceScene, pick_place_scene
from dlam.envs.experts.waypoint import (
    WaypointGains,
    approach_target,
    finger_width,
    finger_yaw,
    waypoint_action,
    wrap_angle,
    yaw_action,
)
from dlam.envs.libero import OBJECT_GRASPED_KEY, OBJECT_POSE_KEY
from dlam.keys import ACTION_KEY, STATE_KEY

__all__ = ["PICK_PLACE_PHASES", "LiberoPickPlaceExpert", "LiberoPickPlaceGains"]

#: Phase names of :meth:`LiberoPickPlaceExpert.phase`, in phase-number order.
PICK_PLACE_PHASES: tuple[str, ...] = (
    "approach",
    "descend",
    "grasp",
    "lift",
    "carry",
    "place",
    "release",
    "retreat",
)
_APPROACH, _DESCEND, _GRASP, _LIFT, _CARRY, _PLACE, _RELEASE, _RETREAT = range(8)
#: Candidate rim grasp directions around a bowl, and half the Panda's finger opening (m).
_RIM_DIRECTIONS = 16
_HALF_OPENING = 0.04


def _quat_to_matrix(quat: torch.Tensor) -> torch.Tensor:
    """Rotation matrices ``[*B, 3, 3]`` of ``(x, y, z, w)`` quaternions ``[*B, 4]``."""
    x, y, z, w = (quat / quat.norm(dim=-1, keepdim=True).clamp_min(1e-12)).unbind(-1)
    rows = [
        1 - 2 * (y * y + z * z),
        2 * (x * y - z * w),
        2 * (x * z + y * w),
        2 * (x * y + z * w),
        1 - 2 * (x * x + z * z),
        2 * (y * z - x * w),
        2 * (x * z - y * w),
        2 * (y * z + x * w),
        1 - 2 * (x * x + y * y),
    ]
    return torch.stack(rows, dim=-1).reshape(*quat.shape[:-1], 3, 3)


def _world_box(
    pose: torch.Tensor, center: torch.Tensor, half: torch.Tensor
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """World box ``(center [*B, 3], half [*B, 3])`` and rotation ``[*B, 3, 3]`` of a posed box."""
    rotation = _quat_to_matrix(pose[..., 3:7])
    world_center = pose[..., :3] + (rotation @ center[..., None])[..., 0]
    world_half = (rotation.abs() @ half[..., None])[..., 0]
    return world_center, world_half, rotation


def _segment_hits_boxes(
    start: torch.Tensor, end: torch.Tensor, low: torch.Tensor, high: torch.Tensor
) -> torch.Tensor:
    """Whether the 2-d segments ``start -> end`` ``[*B, 2]`` cross boxes ``[*B, N, 2]`` (slabs)."""
    start, direction = start[..., None, :], (end - start)[..., None, :]
    safe = torch.where(direction.abs() < 1e-9, torch.full_like(direction, 1e-9), direction)
    t1, t2 = (low - start) / safe, (high - start) / safe
    t_in = torch.minimum(t1, t2).amax(-1).clamp_min(0.0)
    t_out = torch.maximum(t1, t2).amin(-1).clamp_max(1.0)
    return t_in <= t_out


@dataclass(frozen=True)
class LiberoPickPlaceGains(WaypointGains):
    """:class:`~dlam.envs.experts.waypoint.WaypointGains` of :class:`LiberoPickPlaceExpert`,
    with ``yaw_tolerance=0.1`` and ``grasp_tolerance=0.01`` by default, plus its grasp-point,
    carry and release tolerances.

    Attributes:
        max_grasp_width: widest side (metres) grasped across; wider objects are grasped at
            the rim. Defaults to ``0.07`` (the Panda opens to 0.08).
        grasp_depth: deepest centre grasp below the object's top. Defaults to ``0.04``.
        rim_inset: rim grasp point inside the object's edge. Defaults to ``0.012``.
        rim_depth: rim grasp point below the object's top. Defaults to ``0.02``.
        carry_clearance: object bottom above the obstacles while carried. Defaults to
            ``0.04``.
        obstacle_margin: obstacles count as crossed within this distance of the path (on
            top of the object's half width). Defaults to ``0.02``.
        place_tolerance: horizontal error below which the object is lowered. Defaults to
            ``0.01`` (``3 *`` that once it is below carrying height).
        release_height: object bottom above the target body's top when released. Defaults
            to ``0.02``.
        height_tolerance: vertical tolerance of the lift and release heights. Defaults to
            ``0.01``.
        missed_width: finger opening (metres, both fingers) below which a grasp without the
            object counts as missed. Defaults to ``0.002`` (a bowl's rim is
            about 3 mm thick).
    """

    yaw_tolerance: float = 0.1
    grasp_tolerance: float = 0.01
    max_grasp_width: float = 0.07
    grasp_depth: float = 0.04
    rim_inset: float = 0.012
    rim_depth: float = 0.02
    carry_clearance: float = 0.04
    obstacle_margin: float = 0.02
    place_tolerance: float = 0.01
    release_height: float = 0.02
    height_tolerance: float = 0.01
    missed_width: float = 0.002


class LiberoPickPlaceExpert(TensorDictModuleBase):
    """Approach, grasp, lift, carry, place and release for one LIBERO pick-and-place task.

    Phases (:data:`PICK_PLACE_PHASES`), chosen from the observation at every step:

    0. *approach*: gripper open, move over the grasp point, ``hover`` metres above it or
       higher, turning the fingers (see below);
    1. *descend*: once over it (horizontal error below ``xy_tolerance``, yaw error below
       ``yaw_tolerance``), move down to the grasp point;
    2. *grasp*: at the grasp point (3-d error below ``grasp_tolerance``), close the gripper
       (fingers closed below ``missed_width`` without holding it: a miss, open again);
    3. *lift*: once both fingers touch the object (the privileged ``object_grasped``
       flag), keep closing and raise it until its bottom is ``carry_clearance`` above every
       body that the straight path to the target crosses (the target included);
    4. *carry*: at that height, move the object (its body position, which the goal predicates
       test) over the target (the target body's position, or the target region's centre);
    5. *place*: within ``place_tolerance`` of it (horizontally), lower the object until its
       bottom is ``release_height`` above the target body's top;
    6. *release*: there, open the gripper;
    7. *retreat*: with the object released on / in the target, open and move up.

    Without the object held, *release* also follows while the object is over the target and
    above its top (between the opening fingers or falling), and *retreat* once it lies on /
    in the target; a dropped object or a missed grasp sends the expert back to *approach*.

    Grasp point: objects whose horizontal sides are both wider than ``max_grasp_width``
    (LIBERO's bowls) are grasped at the rim, ``rim_inset`` inside their edge on the side
    facing the robot (the far side left the arm out of reach over some plates), or the free
    side closest to it where the outer finger would land on a neighbour (one of 16
    directions), ``rim_depth`` below their top, fingers closing radially; other
    objects at their centre, at most ``grasp_depth`` below their top, fingers closing across
    the narrow side when the wide one is wider than ``max_grasp_width`` (boxes) and in any
    direction otherwise (no turning).

    Position actions are ``clip(gain * error, -1, 1)`` (OSC_POSE moves at most 5 cm per unit
    action); the yaw action is ``clip(rotation_gain * yaw error, -1, 1)`` in phases 0-1 and
    zero after, the other rotations are zero. Gripper: -1 open, +1 close.

    Keys (any batch shape ``*B``; ``<name>`` are BDDL names, see :class:`PickPlaceScene`)::

        in:  ("observation", "state")                    float [*B, 8]   eef pos [3],
                                                                         axis-angle [3],
                                                                         fingers [2]
             ("observation", "object_pose", <name>)      float [*B, 7]   pos [3], quat
                                                                         (x, y, z, w) [4];
                                                                         object, target,
                                                                         target body,
                                                                         obstacles
             ("observation", "object_grasped", <obj>)    bool  [*B, 1]   the object is held
        out: action                                      float32 [*B, 7]

    Args:
        scene: the task's :class:`PickPlaceScene` (:func:`pick_place_scene`); see also
            :meth:`from_env`.

    Keyword Args:
        gains: the gains and tolerances. Defaults to :class:`LiberoPickPlaceGains` ``()``.
        state_key: the proprioceptive state key. Defaults to ``("observation", "state")``.
        pose_key: the parent key of the object poses. Defaults to
            ``("observation", "object_pose")``.
        grasped_key: the parent key of the grasp flags. Defaults to
            ``("observation", "object_grasped")``.
        out_key: the action key. Defaults to ``"action"``.
        **overrides: fields of :class:`LiberoPickPlaceGains` replacing those of ``gains``
            (e.g. ``hover=0.1``).

    Raises:
        ValueError: on a non-positive gain or tolerance, or a scene without the object's or
            the target body's box.
        TypeError: on an override that is not a :class:`LiberoPickPlaceGains` field.

    Examples:
        >>> env = make_libero_env("libero_object", 0, cameras=(), privileged=True,
        ...                       max_episode_steps=280)
        >>> env.rollout(280, LiberoPickPlaceExpert.from_env(env))["next", "success"].any()
        tensor(True)
    """

    def __init__(
        self,
        scene: PickPlaceScene,
        *,
        gains: LiberoPickPlaceGains | None = None,
        state_key: NestedKey = STATE_KEY,
        pose_key: NestedKey = OBJECT_POSE_KEY,
        grasped_key: NestedKey = OBJECT_GRASPED_KEY,
        out_key: NestedKey = ACTION_KEY,
        **overrides: float,
    ) -> None:
        super().__init__()
        self.gains = LiberoPickPlaceGains.resolve(gains, overrides)
        goal = scene.goal
        for name in (goal.object_name, goal.target_body):
            if name not in scene.boxes:
                raise ValueError(
                    f"The scene has no box for {name!r}; it has {sorted(scene.boxes)}."
                )
        self.scene, self.goal = scene, goal
        self.obstacles = [name for name in scene.boxes if name != goal.object_name]
        self._object_box = scene.boxes[goal.object_name]
        self._target_box = scene.boxes[goal.target_body]
        self._obstacle_boxes = (
            torch.stack([scene.boxes[name][0] for name in self.obstacles]),
            torch.stack([scene.boxes[name][1] for name in self.obstacles]),
        )
        # widths of the object's two narrow local axes decide the grasp (static)
        sides = 2 * self._object_box[1]
        self._rim_grasp = bool(sides.sort().values[1] > self.gains.max_grasp_width)
        self.pose_key = pose_key
        names = dict.fromkeys(
            [goal.object_name, goal.target_name, goal.target_body, *self.obstacles]
        )
        self._pose_keys = {name: _join(pose_key, name) for name in names}
        self._grasped_key = _join(grasped_key, goal.object_name)
        self.in_keys = [state_key, *self._pose_keys.values(), self._grasped_key]
        self.out_keys = [out_key]

    @classmethod
    def from_env(cls, env: Any, **kwargs: Any) -> LiberoPickPlaceExpert:
        """The expert of an env's task (:func:`pick_place_scene`; keyword args as the class).

        The env must be built with ``privileged=True`` for the expert to find its keys.
        """
        return cls(pick_place_scene(env), **kwargs)

    def _poses(self, tensordict: TensorDictBase) -> dict[str, torch.Tensor]:
        return {name: tensordict.get(key).float() for name, key in self._pose_keys.items()}

    def _geometry(self, state: torch.Tensor, poses: Mapping[str, torch.Tensor]) -> dict[str, Any]:
        """Everything the phases and the targets need, from the state and poses ``[*B, ...]``."""
        eef = state[..., :3]
        center, half, rotation = _world_box(poses[self.goal.object_name], *self._object_box)
        bottom = center[..., 2] - half[..., 2]
        target_center, target_half, _ = _world_box(poses[self.goal.target_body], *self._target_box)
        surface = target_center[..., 2] + target_half[..., 2]
        # the goal predicates compare body (or site) positions, not box centres
        target_xy = poses[self.goal.target_name][..., :2]
        anchor = poses[self.goal.object_name][..., :2]
        # the object's local axes: the most vertical one is its height, the others its sides
        local_half = self._object_box[1].to(state).expand(*state.shape[:-1], 3)
        vertical = rotation[..., 2, :].abs()
        is_up = vertical == vertical.amax(-1, keepdim=True)
        narrow = torch.where(is_up, torch.inf, local_half).argmin(-1)
        narrow_axis = torch.gather(
            rotation[..., :2, :], -1, narrow[..., None, None].expand(*narrow.shape, 2, 1)
        )[..., 0]
        narrow_half = torch.gather(local_half, -1, narrow[..., None])[..., 0]
        wide_half = torch.where(is_up, -torch.inf, local_half).amax(-1)
        top = center[..., 2] + half[..., 2]
        obstacle_center, obstacle_half, _ = _world_box(
            torch.stack([poses[name] for name in self.obstacles], dim=-2), *self._obstacle_boxes
        )
        if self._rim_grasp:
            radius = torch.minimum(narrow_half, wide_half) - self.gains.rim_inset
            grasp_z = top - self.gains.rim_depth
            toward = self._rim_direction(center, radius, grasp_z, obstacle_center, obstacle_half)
            grasp_xy = center[..., :2] + radius[..., None] * toward
            fingers = toward
            turn = torch.ones_like(top, dtype=torch.bool)
        else:
            grasp_xy = center[..., :2]
            grasp_z = torch.maximum(top - self.gains.grasp_depth, center[..., 2])
            fingers = narrow_axis
            turn = 2 * wide_half > self.gains.max_grasp_width
        yaw_error = wrap_angle(
            torch.atan2(fingers[..., 1], fingers[..., 0]) - finger_yaw(state), torch.pi
        )
        yaw_error = torch.where(turn, yaw_error, torch.zeros_like(yaw_error))
        grasp = torch.cat([grasp_xy, grasp_z[..., None]], dim=-1)
        # carrying height: above everything the straight path to the target crosses
        reach = half[..., None, :2].amax(-1, keepdim=True) + self.gains.obstacle_margin
        crossed = _segment_hits_boxes(
            center[..., :2],
            target_xy,
            obstacle_center[..., :2] - obstacle_half[..., :2] - reach,
            obstacle_center[..., :2] + obstacle_half[..., :2] + reach,
        )
        tops = torch.where(crossed, obstacle_center[..., 2] + obstacle_half[..., 2], -torch.inf)
        carry = torch.maximum(tops.amax(-1), surface) + self.gains.carry_clearance
        return {
            "width": finger_width(state),
            "eef": eef,
            "center": center,
            "anchor": anchor,
            "half": half,
            "bottom": bottom,
            "grasp": grasp,
            "yaw_error": yaw_error,
            "target_xy": target_xy,
            "surface": surface,
            "carry": carry,
            "release": surface + self.gains.release_height,
        }

    def _rim_direction(
        self,
        center: torch.Tensor,
        radius: torch.Tensor,
        grasp_z: torch.Tensor,
        obstacle_center: torch.Tensor,
        obstacle_half: torch.Tensor,
    ) -> torch.Tensor:
        """Unit ``[*B, 2]`` from the object's centre to its rim grasp point.

        The side facing the robot, unless the outer finger would come down on an obstacle
        there (one whose top is above the fingertips); then the free side closest to it.
        """
        angles = torch.arange(_RIM_DIRECTIONS, device=center.device) * (
            2 * torch.pi / _RIM_DIRECTIONS
        )
        directions = torch.stack([angles.cos(), angles.sin()], dim=-1).to(center)  # [K, 2]
        # outer finger: half the opening outside the grasp point, plus a finger's thickness
        reach = radius[..., None, None] + _HALF_OPENING + 0.01
        finger = center[..., None, :2] + reach * directions  # [*B, K, 2]
        low = obstacle_center[..., :2] - obstacle_half[..., :2] - 0.01
        high = obstacle_center[..., :2] + obstacle_half[..., :2] + 0.01
        inside = (finger[..., :, None, :] > low[..., None, :, :]) & (
            finger[..., :, None, :] < high[..., None, :, :]
        )
        tall = obstacle_center[..., 2] + obstacle_half[..., 2] > grasp_z[..., None] - 0.01
        blocked = (inside.all(-1) & tall[..., None, :]).any(-1)  # [*B, K]
        robot = self.scene.robot_base[:2].to(center) - center[..., :2]
        robot = robot / robot.norm(dim=-1, keepdim=True).clamp_min(1e-9)
        score = (directions * robot[..., None, :]).sum(-1) - 10.0 * blocked
        best = score.argmax(-1)
        return directions[best]

    def _placed(self, geometry: Mapping[str, torch.Tensor]) -> torch.Tensor:
        """Whether the (released) object lies where the goal wants it (approximately)."""
        offset = (geometry["anchor"] - geometry["target_xy"]).abs()
        low = geometry["bottom"] < geometry["surface"] + self.gains.release_height
        if self.scene.region_half_size is not None:
            inside = (offset < self.scene.region_half_size[:2].to(offset)).all(-1)
            return inside & (geometry["bottom"] < geometry["surface"])
        return (offset.norm(dim=-1) < 0.03) & low

    def _phase(self, geometry: Mapping[str, torch.Tensor], held: torch.Tensor) -> torch.Tensor:
        eef, grasp = geometry["eef"], geometry["grasp"]
        error = grasp - eef
        above = (error[..., :2].norm(dim=-1) < self.gains.xy_tolerance) & (
            geometry["yaw_error"].abs() < self.gains.yaw_tolerance
        )
        at_grasp = error.norm(dim=-1) < self.gains.grasp_tolerance
        phase = torch.full(held.shape, _APPROACH, dtype=torch.int64, device=held.device)
        phase[above] = _DESCEND
        phase[at_grasp & (geometry["width"] > self.gains.missed_width)] = _GRASP
        bottom, carry = geometry["bottom"], geometry["carry"]
        offset = (geometry["target_xy"] - geometry["anchor"]).norm(dim=-1)
        # let go: over the target, not yet down (still between the opening fingers, falling)
        phase[(offset < 3 * self.gains.place_tolerance) & (bottom > geometry["surface"])] = _RELEASE
        phase[self._placed(geometry)] = _RETREAT
        # held: lift, carry, place, release
        low = bottom < carry - self.gains.height_tolerance
        near = (offset < self.gains.place_tolerance) | (
            (offset < 3 * self.gains.place_tolerance) & low
        )
        held_phase = torch.where(low, _LIFT, _CARRY)
        held_phase = torch.where(near, _PLACE, held_phase)
        released = near & (bottom < geometry["release"] + self.gains.height_tolerance)
        held_phase = torch.where(released, _RELEASE, held_phase)
        return torch.where(held, held_phase, phase)

    def phase(self, tensordict: TensorDictBase) -> torch.Tensor:
        """The phase number (:data:`PICK_PLACE_PHASES`) of every batch element: ``int64 [*B]``."""
        state = tensordict.get(self.in_keys[0]).float()
        geometry = self._geometry(state, self._poses(tensordict))
        return self._phase(geometry, tensordict.get(self._grasped_key)[..., 0].bool())

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        state = tensordict.get(self.in_keys[0]).float()
        geometry = self._geometry(state, self._poses(tensordict))
        phase = self._phase(geometry, tensordict.get(self._grasped_key)[..., 0].bool())
        eef, grasp, bottom = geometry["eef"], geometry["grasp"], geometry["bottom"]

        def select(mask: torch.Tensor, value: torch.Tensor, other: torch.Tensor) -> torch.Tensor:
            return torch.where(mask[..., None], value, other)

        # approach: over the grasp point, never lower than now (a drift out of the descend
        # tolerance corrects sideways instead of climbing back up)
        target = approach_target(eef, grasp, self.gains.hover)
        target = select(phase == _DESCEND, grasp, target)
        target = select(phase == _GRASP, grasp, target)
        # held: move the object (its offset from the eef is kept) to the waypoint
        move_xy = geometry["target_xy"] - geometry["anchor"]
        lift = eef.clone()
        lift[..., 2] = eef[..., 2] + (geometry["carry"] - bottom)
        carry = lift.clone()
        carry[..., :2] = eef[..., :2] + move_xy
        place = carry.clone()
        place[..., 2] = eef[..., 2] + (geometry["release"] - bottom)
        retreat = eef.clone()
        retreat[..., 2] = eef[..., 2] + self.gains.hover
        target = select(phase == _LIFT, lift, target)
        target = select(phase == _CARRY, carry, target)
        target = select(phase == _PLACE, place, target)
        target = select(phase == _RELEASE, eef, target)
        target = select(phase == _RETREAT, retreat, target)
        turn = yaw_action(
            geometry["yaw_error"], phase <= _DESCEND, rotation_gain=self.gains.rotation_gain
        )
        closed = (phase >= _GRASP) & (phase <= _PLACE)
        action = waypoint_action(eef, target, turn, closed, gain=self.gains.gain)
        tensordict.set(self.out_keys[0], action)
        return tensordict

    def extra_repr(self) -> str:
        goal = self.goal
        return (
            f"({goal.relation} {goal.object_name} {goal.target_name}), "
            f"rim_grasp={self._rim_grasp}, obstacles={len(self.obstacles)}"
        )


def _join(parent: NestedKey, name: str) -> tuple[str, ...]:
    return (*((parent,) if isinstance(parent, str) else parent), name)
