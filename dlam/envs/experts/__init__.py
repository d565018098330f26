"""Scripted experts: MetaWorld's own policies, waypoint experts for robosuite Lift, Stack and
PickPlaceCan and for LIBERO's pick-and-place tasks; held Gaussian action noise for any of them
(:mod:`dlam.envs.experts.noise`).

The robosuite and LIBERO experts share their approach and grasp gains
(:class:`WaypointGains`, :mod:`dlam.envs.experts.waypoint`). Their success is measured by
:mod:`dlam.envs.experts.robosuite_success` and :mod:`dlam.envs.experts.libero_success`
(command lines, not imported here).
"""

from dlam.envs.experts.libero import PICK_PLACE_PHASES, LiberoPickPlaceExpert, LiberoPickPlaceGains
from dlam.envs.experts.libero_scene import (
    PickPlaceGoal,
    PickPlaceScene,
    body_box,
    pick_place_goal,
    pick_place_scene,
)
from dlam.envs.experts.metaworld import MetaWorldExpertPolicy
from dlam.envs.experts.noise import HeldGaussianNoise, NoisyExpert
from dlam.envs.experts.robosuite import (
    LiftExpertPolicy,
    LiftGains,
    PickPlaceCanExpertPolicy,
    PickPlaceCanGains,
    PlaceExpertPolicy,
    PlaceGains,
    RobosuiteExpert,
    StackExpertPolicy,
    cube_yaw,
    grasp_phase,
)
from dlam.envs.experts.waypoint import (
    WaypointGains,
    approach_target,
    finger_yaw,
    waypoint_action,
)

__all__ = [
    "PICK_PLACE_PHASES",
    "HeldGaussianNoise",
    "LiberoPickPlaceExpert",
    "LiberoPickPlaceGains",
    "LiftExpertPolicy",
    "LiftGains",
    "MetaWorldExpertPolicy",
    "NoisyExpert",
    "PickPlaceCanExpertPolicy",
    "PickPlaceCanGains",
    "PickPlaceGoal",
    "PickPlaceScene",
    "PlaceExpertPolicy",
    "PlaceGains",
    "RobosuiteExpert",
    "StackExpertPolicy",
    "WaypointGains",
    "approach_target",
    "body_box",
    "cube_yaw",
    "finger_yaw",
    "grasp_phase",
    "pick_place_goal",
    "pick_place_scene",
    "waypoint_action",
]
