"""Collection: build an episode dataset from a named source (``data.source``).

Every source is registered in :data:`COLLECTION_SOURCES` and shares :class:`CollectOptions`
(:mod:`dlam.data.collect.base`); the simulator sources share one rollout loop,
:func:`collect_expert_rollouts` (:mod:`dlam.data.collect.expert_rollouts`). robosuite and
LIBERO need the ``libero`` extra, imported only when their source runs.

| ``data.source`` | function | what it writes |
| --- | --- | --- |
| ``metaworld`` | :func:`collect_metaworld` | MetaWorld MT50 scripted-expert rollouts |
| ``robosuite`` | :func:`collect_robosuite` | robosuite Lift / Stack / PickPlaceCan experts |
| ``libero`` | :func:`collect_libero` | LIBERO-Object / -Spatial pick-and-place expert |
| ``video_folder`` | :func:`collect_video_folder` | a folder of video files, one per episode |
| ``lerobot`` | :func:`collect_lerobot` | a local LeRobot-format dataset |

Example::

    from dlam.data import COLLECTION_SOURCES
    path = COLLECTION_SOURCES["metaworld"]("data/mw", tasks=["reach"], episodes_per_task=2)

A new source is a module here with a function ``collect_<name>(path, *, <its options>,
**options) -> Path`` decorated with ``@COLLECTION_SOURCES.register("<name>")``, imported below,
and a ``dlam/configs/data/<name>.yaml``.
"""

from dlam.data.collect.base import COLLECTION_SOURCES, CollectOptions
from dlam.data.collect.expert_rollouts import ExpertSource, collect_expert_rollouts, episode_seed
from dlam.data.collect.importers import collect_lerobot, collect_video_folder
from dlam.data.collect.libero import (
    LIBERO_EXPERT_SUITES,
    LIBERO_FPS,
    collect_libero,
    libero_task_name,
)
from dlam.data.collect.metaworld import collect_metaworld
from dlam.data.collect.robosuite import ROBOSUITE_FPS, collect_robosuite

__all__ = [
    "COLLECTION_SOURCES",
    "CollectOptions",
    "ExpertSource",
    "LIBERO_EXPERT_SUITES",
    "LIBERO_FPS",
    "ROBOSUITE_FPS",
    "collect_expert_rollouts",
    "collect_libero",
    "collect_lerobot",
    "collect_metaworld",
    "collect_robosuite",
    "collect_video_folder",
    "episode_seed",
    "libero_task_name",
]
