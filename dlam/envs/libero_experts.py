"""The LIBERO expert's former module, kept as an import path and as the command line
``python -m dlam.envs.libero_experts`` (same options): the expert lives in
:mod:`dlam.envs.experts.libero`, the task reading in :mod:`dlam.envs.experts.libero_scene` and
the success measurement in :mod:`dlam.envs.experts.libero_success`."""

import sys

from dlam.envs.experts.libero import PICK_PLACE_PHASES, LiberoPickPlaceExpert
from dlam.envs.experts.libero_scene import (
    PickPlaceGoal,
    PickPlaceScene,
    body_box,
    pick_place_goal,
    pick_place_scene,
)
from dlam.envs.experts.libero_success import main, measure

__all__ = [
    "PICK_PLACE_PHASES",
    "LiberoPickPlaceExpert",
    "PickPlaceGoal",
    "PickPlaceScene",
    "body_box",
    "main",
    "measure",
    "pick_place_goal",
    "pick_place_scene",
]

if __name__ == "__main__":
    sys.exit(main())
