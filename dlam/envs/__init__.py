"""dlam.envs: env factories and transforms (MetaWorld, LIBERO, robosuite), scripted experts,
rendering fixes.

LIBERO and robosuite need the ``libero`` extra, imported only when one of their envs is built.
A MuJoCo GL back end that cannot start (``MUJOCO_GL=osmesa`` without libosmesa6) raises
:class:`RenderingSetupError`, which says what to install.
"""

# first: it imports mujoco, translating a GL back end that fails on import (MUJOCO_GL=egl)
from dlam.envs._rendering import RenderingSetupError
from dlam.envs.experts import (
    LiberoPickPlaceExpert,
    LiftExpertPolicy,
    MetaWorldExpertPolicy,
    PickPlaceCanExpertPolicy,
    PlaceExpertPolicy,
    StackExpertPolicy,
    WaypointGains,
    pick_place_goal,
)
from dlam.envs.instructions import METAWORLD_INSTRUCTIONS, metaworld_instruction
from dlam.envs.latent_target import LatentTargetTransform, encode_latent_targets
from dlam.envs.libero import (
    LIBERO_CAMERAS,
    LIBERO_PRESETS,
    LIBERO_SUITES,
    OBJECT_GRASPED_KEY,
    OBJECT_POSE_KEY,
    LiberoTaskEnv,
    libero_suite_tasks,
    make_libero_env,
    make_libero_env_from_preset,
)
from dlam.envs.libero_config import LiberoSetupError, setup_libero
from dlam.envs.metaworld import (
    FULL_STATE_KEY,
    METAWORLD_PRESETS,
    MetaWorldWrapper,
    make_metaworld_env,
    make_metaworld_env_from_preset,
)
from dlam.envs.metaworld_tasks import (
    FLIPPED_CAMERAS,
    METAWORLD_CAMERAS,
    METAWORLD_TIERS,
    MT10_TASKS,
    MT50_TASKS,
    canonical_task,
    validate_cameras,
)
from dlam.envs.robosuite import (
    OBJECT_STATE_KEY,
    ROBOSUITE_CAMERAS,
    ROBOSUITE_INSTRUCTIONS,
    RobosuiteTaskEnv,
    make_robosuite_env,
)
from dlam.envs.transforms import LanguageInstruction, RenderCameras

__all__ = [
    "FLIPPED_CAMERAS",
    "FULL_STATE_KEY",
    "LanguageInstruction",
    "METAWORLD_CAMERAS",
    "METAWORLD_INSTRUCTIONS",
    "METAWORLD_PRESETS",
    "METAWORLD_TIERS",
    "MT10_TASKS",
    "MT50_TASKS",
    "MetaWorldExpertPolicy",
    "MetaWorldWrapper",
    "RenderCameras",
    "RenderingSetupError",
    "canonical_task",
    "make_metaworld_env",
    "make_metaworld_env_from_preset",
    "metaworld_instruction",
    "validate_cameras",
    "LatentTargetTransform",
    "encode_latent_targets",
    "LIBERO_CAMERAS",
    "LIBERO_PRESETS",
    "LIBERO_SUITES",
    "LiberoPickPlaceExpert",
    "LiberoSetupError",
    "LiberoTaskEnv",
    "OBJECT_GRASPED_KEY",
    "OBJECT_POSE_KEY",
    "libero_suite_tasks",
    "make_libero_env",
    "make_libero_env_from_preset",
    "pick_place_goal",
    "setup_libero",
    "OBJECT_STATE_KEY",
    "ROBOSUITE_CAMERAS",
    "ROBOSUITE_INSTRUCTIONS",
    "RobosuiteTaskEnv",
    "make_robosuite_env",
    "LiftExpertPolicy",
    "PickPlaceCanExpertPolicy",
    "PlaceExpertPolicy",
    "StackExpertPolicy",
    "WaypointGains",
]
