"""The robosuite experts' former module, kept as an import path: they live in
:mod:`dlam.envs.experts.robosuite` (the shared waypoint control in
:mod:`dlam.envs.experts.waypoint`)."""

from dlam.envs.experts.robosuite import (
    LiftExpertPolicy,
    PickPlaceCanExpertPolicy,
    PlaceExpertPolicy,
    StackExpertPolicy,
    cube_yaw,
    grasp_phase,
)
from dlam.envs.experts.waypoint import approach_target, finger_yaw, waypoint_action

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
