"""Build an episode dataset: MetaWorld, robosuite or LIBERO expert rollouts, or an import of
video / LeRobot data.

Examples::

    # all 50 MT50 tasks x 10 episodes, cameras corner2 + gripperPOV at 64x64 (resumes on rerun)
    MUJOCO_GL=osmesa python -m dlam.recipes.collect
    # a quick subset with action noise
    python -m dlam.recipes.collect data.tasks=[reach,door-open] data.episodes_per_task=2 \\
        data.action_noise_std=0.1 data.path=data/mw_small
    # the viewpoint of the alam evaluation protocol (corner2 moved; recorded in metadata["render"])
    python -m dlam.recipes.collect data.env_preset=alam data.path=data/mw_alam
    # robosuite Lift / Stack / PickPlaceCan scripted experts (needs the libero extra)
    MUJOCO_GL=osmesa python -m dlam.recipes.collect data=robosuite data.path=data/robosuite
    python -m dlam.recipes.collect data=robosuite data.tasks=[Lift] data.episodes_per_task=2 \\
        data.resolution=32 data.path=data/lift_small
    # LIBERO-Object (or libero_spatial) pick-and-place experts, all 10 tasks (libero extra)
    MUJOCO_GL=osmesa python -m dlam.recipes.collect data=libero data.path=data/libero_object
    python -m dlam.recipes.collect data=libero data.suite=libero_spatial data.task_ids=[0,1] \\
        data.episodes_per_task=2 data.path=data/spatial_small
    # a folder of videos, or a local LeRobot dataset
    python -m dlam.recipes.collect data=video_folder data.src=/videos data.path=data/videos
    python -m dlam.recipes.collect data=lerobot data.src=/lerobot/pusht data.path=data/pusht

``data.source`` picks the source in :data:`dlam.data.COLLECTION_SOURCES`; the other keys of the
``data`` group are its options (:mod:`dlam.data.collect`). Every episode is kept, successful or
not, with its outcome in the episode table (``success``).
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Any

import hydra
from omegaconf import DictConfig, OmegaConf

from dlam.configs.presets import with_preset
from dlam.data import COLLECTION_SOURCES
from dlam.recipes import CONFIG_PATH

__all__ = ["main", "run"]

logger = logging.getLogger(__name__)


def run(cfg: DictConfig, **factories: Any) -> Path:
    """Builds the dataset described by ``cfg`` (the composed ``collect`` config).

    Args:
        cfg (DictConfig): ``data`` (a ``configs/data`` group: ``source``, ``path`` and the
            source's options), ``resume``, ``overwrite``, ``progress``.
        **factories: factory overrides of the source: ``make_env`` / ``make_policy``
            (MetaWorld), ``make_env`` / ``make_expert`` (robosuite, LIBERO).

    Returns:
        The dataset path.

    Raises:
        ValueError: on an unknown ``data.source`` (the message lists the valid ones).
    """
    options = OmegaConf.to_container(cfg.data, resolve=True)
    collect = COLLECTION_SOURCES[options.pop("source")]
    return collect(
        options.pop("path"),
        **options,
        resume=cfg.resume,
        overwrite=cfg.overwrite,
        progress=cfg.progress,
        **factories,
    )


@with_preset("collect")
@hydra.main(version_base=None, config_path=CONFIG_PATH, config_name="collect")
def main(cfg: DictConfig) -> None:
    """Hydra entry point of ``python -m dlam.recipes.collect``."""
    path = run(cfg)
    logger.info("Dataset ready at %s.", path.resolve())


if __name__ == "__main__":
    main()
