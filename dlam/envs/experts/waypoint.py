"""What the waypoint scripted experts (robosuite and LIBERO) share: their gains and grasp
tolerances (:class:`WaypointGains`) and the proportional OSC_POSE control towards a waypoint.

Every expert moves its end effector towards a waypoint chosen from the observation: the
position action is ``clip(gain * (target - eef), -1, 1)`` (OSC_POSE moves at most 5 cm per unit
action), the yaw action ``clip(rotation_gain * yaw error, -1, 1)`` while approaching and
descending (:func:`yaw_action`), the gripper ``+1`` closing and ``-1`` opening
(:func:`waypoint_action`).

State layout (``("observation", "state")``, both suites)::

    float [*B, 8]   eef position [3], eef axis-angle [3], finger positions [2]
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, TypeVar

import torch

__all__ = [
    "WaypointGains",
    "approach_target",
    "check_positive",
    "finger_width",
    "finger_yaw",
    "wrap_angle",
    "waypoint_action",
    "yaw_action",
]

GainsT = TypeVar("GainsT", bound="WaypointGains")


def check_positive(**values: float | None) -> None:
    """Raises ``ValueError`` naming the first value that is not positive (``None`` is skipped)."""
    for name, value in values.items():
        if value is not None and value <= 0:
            raise ValueError(f"{name} must be positive, got {value}.")


@dataclass(frozen=True)
class WaypointGains:
    """Gains and tolerances of approaching, turning to and grasping an object, shared by the
    scripted experts; each expert's subclass adds the tolerances of its later phases.

    Every field is a positive float (metres, radians, or action units per metre / radian).

    Attributes:
        hover: approach height above the grasp point, in metres. Defaults to ``0.08``.
        gain: proportional gain from metres to action units. Defaults to ``10.0``.
        rotation_gain: gain from radians of yaw error to action units. Defaults to ``3.0``.
        xy_tolerance: horizontal error below which the gripper descends. Defaults to ``0.01``.
        yaw_tolerance: yaw error (radians) below which the gripper descends. Defaults to
            ``0.08`` (4.6 degrees).
        grasp_tolerance: 3-d error below which the gripper closes. Defaults to ``0.012``.

    Raises:
        ValueError: on a non-positive field (the message names it).
    """

    hover: float = 0.08
    gain: float = 10.0
    rotation_gain: float = 3.0
    xy_tolerance: float = 0.01
    yaw_tolerance: float = 0.08
    grasp_tolerance: float = 0.012

    def __post_init__(self) -> None:
        values = {field.name: getattr(self, field.name) for field in dataclasses.fields(self)}
        check_positive(**values)
        for name, value in values.items():
            object.__setattr__(self, name, float(value))

    @classmethod
    def resolve(cls: type[GainsT], gains: GainsT | None, overrides: dict[str, Any]) -> GainsT:
        """``gains`` (default: ``cls()``) with the fields named in ``overrides`` replaced.

        Raises:
            TypeError: an override that is not a field (the message lists the fields).
            ValueError: a non-positive value.
        """
        base = cls() if gains is None else gains
        names = [field.name for field in dataclasses.fields(base)]
        unknown = sorted(set(overrides) - set(names))
        if unknown:
            raise TypeError(
                f"{type(base).__name__} has no field {unknown[0]!r}; its fields are {names}."
            )
        return dataclasses.replace(base, **overrides) if overrides else base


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
    """Yaw ``[*B]`` (radians) of the Panda fingers' closing axis: the end effector's y axis.

    Args:
        state: ``[*B, 8]`` (axis-angle at ``[..., 3:6]``).
    """
    rotation = _axis_angle_to_matrix(state[..., 3:6])
    return torch.atan2(rotation[..., 1, 1], rotation[..., 0, 1])


def finger_width(state: torch.Tensor) -> torch.Tensor:
    """Finger opening ``[*B]``: the two finger positions' magnitudes, summed (open: 0.08)."""
    return state[..., 6].abs() + state[..., 7].abs()


def wrap_angle(angle: torch.Tensor, period: float) -> torch.Tensor:
    """``angle`` wrapped into ``[-period / 2, period / 2)``."""
    return torch.remainder(angle + period / 2, period) - period / 2


def approach_target(eef: torch.Tensor, position: torch.Tensor, hover: float) -> torch.Tensor:
    """Approach waypoint ``[*B, 3]``: ``hover`` metres over ``position``, or the eef's height
    if higher (a drift out of the descend tolerance corrects sideways instead of climbing).

    Args:
        eef: ``[*B, 3]``. position: ``[*B, 3]``.
    """
    target = position.clone()
    target[..., 2] = torch.maximum(position[..., 2] + hover, eef[..., 2])
    return target


def yaw_action(
    yaw_error: torch.Tensor, turning: torch.Tensor, *, rotation_gain: float
) -> torch.Tensor:
    """Yaw action ``[*B]``: ``clip(rotation_gain * yaw_error, -1, 1)`` where ``turning``, else 0.

    Args:
        yaw_error: ``[*B]`` radians. turning: ``bool [*B]`` (the approach and descend phases).
    """
    return torch.where(turning, (rotation_gain * yaw_error).clamp(-1.0, 1.0), 0.0)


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
