"""Build an episode dataset: MetaWorld or robosuite expert rollouts, or an import of video /
LeRobot data.

Examples::

    # all 50 MT50 tasks x 10 episodes, cameras corner2 + gripperPOV at 64x64 (resumes on rerun)
    MUJOCO_GL=osmesa python -m dlam.recipes.collect
    # a quick subset with action noise
    python -m dlam.recipes.collect data.tasks=[reach,door-open] data.episodes_per_task=2 \\
        data.action_noise_std=0.1 data.path=data/mw_small
    # robosuite Lift / Stack / PickPlaceCan scripted experts (needs the libero extra)
    MUJOCO_GL=osmesa python -m dlam.recipes.collect data=robosuite data.path=data/robosuite
    python -m dlam.recipes.collect data=robosuite data.tasks=[Lift] data.episodes_per_task=2 \\
        data.resolution=32 data.path=data/lift_small
    # a folder of videos, or a local LeRobot dataset
    python -m dlam.recipes.collect data=video_folder data.src=/videos data.path=data/videos
    python -m dlam.recipes.collect data=lerobot data.src=/lerobot/pusht data.path=data/pusht

The simulator sources share one loop, :func:`dlam.data.collect_expert_rollouts`: a source is a
:class:`dlam.data.ExpertSource` (an env factory and an expert factory). Every episode is kept,
successful or not, with its outcome in the episode table (``success``). A new simulator source
is a ``collect_<name>`` function building its ``ExpertSource``, a ``_collect_<name>_cfg``
adapter, an entry in :data:`SOURCES` and a ``configs/data/<name>.yaml``.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import hydra
from omegaconf import DictConfig, OmegaConf

from dlam.data import (
    ExpertSource,
    collect_expert_rollouts,
    episode_seed,
    import_lerobot,
    import_video_folder,
)
from dlam.data.format import read_metadata
from dlam.recipes import CONFIG_PATH

__all__ = [
    "ROBOSUITE_FPS",
    "SOURCES",
    "collect_metaworld",
    "collect_robosuite",
    "episode_seed",
    "main",
    "run",
]


logger = logging.getLogger(__name__)

#: Frame rate of robosuite rollouts: one frame per control step at robosuite's default 20 Hz.
ROBOSUITE_FPS = 20.0


def _finished(path: Path, overwrite: bool) -> bool:
    """Whether ``path`` already holds a finished dataset to keep (a foreign directory raises)."""
    if overwrite or not path.exists():
        return False
    read_metadata(path)
    logger.info(
        "%s already holds a finished dataset; nothing to do (overwrite=true redoes it).", path
    )
    return True


def _metaworld_parts() -> tuple[Callable[..., Any], Callable[..., Any], Sequence[str]]:
    from dlam.envs import MT50_TASKS, MetaWorldExpertPolicy, make_metaworld_env

    return make_metaworld_env, MetaWorldExpertPolicy, MT50_TASKS


def collect_metaworld(
    path: str | Path,
    *,
    tasks: Sequence[str] | None = None,
    episodes_per_task: int = 10,
    cameras: Sequence[str] = ("corner2", "gripperPOV"),
    resolution: int = 64,
    max_episode_steps: int = 200,
    action_noise_std: float = 0.0,
    terminate_on_success: bool = False,
    seed: int = 0,
    fps: float = 80.0,
    heldout_fraction: float = 0.1,
    split_seed: int = 0,
    resume: bool = True,
    overwrite: bool = False,
    progress: bool = True,
    make_env: Callable[..., Any] | None = None,
    make_policy: Callable[..., Any] | None = None,
) -> Path:
    """Rolls the MetaWorld scripted experts and writes every episode into a dataset.

    Each episode runs in a fresh env seeded by :func:`episode_seed`; an interrupted run resumes
    after its last complete episode (:func:`dlam.data.collect_expert_rollouts`).

    Args:
        path (str or Path): dataset directory to write.

    Keyword Args:
        tasks (sequence of str, optional): MetaWorld v3 task names; all MT50 tasks by default.
        episodes_per_task (int, optional): episodes per task. Defaults to ``10``.
        cameras (sequence of str, optional): cameras to render.
        resolution (int, optional): square frame size. Defaults to ``64``.
        max_episode_steps (int, optional): steps per episode. Defaults to ``200``.
        action_noise_std (float, optional): Gaussian noise on the expert's actions.
        terminate_on_success (bool, optional): end an episode at its first success.
        seed (int, optional): base seed. Defaults to ``0``.
        fps (float, optional): frame rate written to the metadata (MetaWorld steps at 80 Hz).
        heldout_fraction (float, optional): held-out fraction, stratified per task.
        split_seed (int, optional): split seed.
        resume (bool, optional): continue ``<path>.incomplete``. Defaults to ``True``.
        overwrite (bool, optional): replace an existing dataset at ``path``.
        progress (bool, optional): show a tqdm bar with frames/s.
        make_env (callable, optional): env factory with the signature of
            ``dlam.envs.make_metaworld_env`` (default: that one).
        make_policy (callable, optional): policy factory with the signature of
            ``dlam.envs.MetaWorldExpertPolicy`` (default: that one).

    Returns:
        The dataset path.
    """
    path = Path(path)
    if _finished(path, overwrite):
        return path
    if make_env is None or make_policy is None or tasks is None:
        default_env, default_policy, all_tasks = _metaworld_parts()
        make_env, make_policy = make_env or default_env, make_policy or default_policy
        unknown = [t for t in tasks or () if t not in all_tasks]
        if unknown:
            raise ValueError(f"Unknown MetaWorld tasks {unknown}; valid tasks: {list(all_tasks)}.")
        tasks = list(all_tasks) if tasks is None else list(tasks)

    def env_for(task: str, episode: int, rollout_seed: int) -> Any:
        return make_env(
            task,
            cameras=tuple(cameras),
            resolution=resolution,
            max_episode_steps=max_episode_steps,
            seed=rollout_seed,
            terminate_on_success=terminate_on_success,
        )

    def policy_for(task: str, env: Any, rollout_seed: int) -> Any:
        return make_policy(task, noise_std=action_noise_std, seed=rollout_seed)

    return collect_expert_rollouts(
        path,
        ExpertSource("metaworld", env_for, policy_for),
        tasks=tasks,
        episodes_per_task=episodes_per_task,
        cameras=cameras,
        resolution=resolution,
        max_episode_steps=max_episode_steps,
        fps=fps,
        seed=seed,
        heldout_fraction=heldout_fraction,
        split_seed=split_seed,
        resume=resume,
        overwrite=overwrite,
        progress=progress,
        info={"action_noise_std": action_noise_std, "terminate_on_success": terminate_on_success},
    )


def _robosuite_parts() -> tuple[Callable[..., Any], Callable[..., Any], Mapping[str, int]]:
    # imported here: running ``python -m dlam.envs.robosuite_expert_success`` must find it
    # absent from sys.modules
    from dlam.envs import make_robosuite_env
    from dlam.envs.robosuite_expert_success import EXPERT_EPISODE_STEPS, make_expert

    return make_robosuite_env, make_expert, EXPERT_EPISODE_STEPS


def collect_robosuite(
    path: str | Path,
    *,
    tasks: Sequence[str] | None = None,
    episodes_per_task: int = 10,
    cameras: Sequence[str] = ("agentview", "robot0_eye_in_hand"),
    resolution: int = 64,
    max_episode_steps: int | None = None,
    terminate_on_success: bool = True,
    seed: int = 0,
    fps: float = ROBOSUITE_FPS,
    heldout_fraction: float = 0.1,
    split_seed: int = 0,
    resume: bool = True,
    overwrite: bool = False,
    progress: bool = True,
    make_env: Callable[..., Any] | None = None,
    make_expert: Callable[..., Any] | None = None,
) -> Path:
    """Rolls the robosuite scripted experts (Lift, Stack, PickPlaceCan) into a dataset.

    The same loop and layout as :func:`collect_metaworld`: episode ``e`` of ``task`` runs in a
    fresh :class:`~dlam.envs.RobosuiteTaskEnv` (fast render settings: no shadows, no
    reflections) seeded with ``episode_seed(seed, task, e)`` (robosuite's object placements),
    driven by the task's expert (:func:`dlam.envs.robosuite_expert_success.make_expert`).
    robosuite tasks have no language: each episode stores its task's fixed instruction,
    :data:`dlam.envs.ROBOSUITE_INSTRUCTIONS` (``"lift the red cube"``, ``"stack the red cube
    on the green cube"``, ``"pick up the can and place it in its bin"``). Stored per frame:
    both cameras uint8 ``[T, 3, H, W]``, ``action`` float32 ``[T, 7]`` (OSC delta pose +
    gripper), ``("observation", "state")`` float32 ``[T, 8]``.

    Args:
        path (str or Path): dataset directory to write.

    Keyword Args:
        tasks (sequence of str, optional): tasks with an expert; all three by default.
        episodes_per_task (int, optional): episodes per task. Defaults to ``10``.
        cameras (sequence of str, optional): cameras to render, from
            :data:`dlam.envs.ROBOSUITE_CAMERAS`. Defaults to agentview and the wrist camera.
        resolution (int, optional): square frame size. Defaults to ``64``.
        max_episode_steps (int, optional): steps per episode; ``None``: per task,
            :data:`~dlam.envs.robosuite_expert_success.EXPERT_EPISODE_STEPS` (150 / 250 /
            300, 2-3 times the experts' mean steps to success).
        terminate_on_success (bool, optional): end an episode at its first success (as
            LIBERO episodes do); otherwise the rest of the step limit is mostly the expert
            hovering. Defaults to ``True``.
        seed (int, optional): base seed. Defaults to ``0``.
        fps (float, optional): frame rate written to the metadata (20 Hz control).
        heldout_fraction (float, optional): held-out fraction, stratified per task.
        split_seed (int, optional): split seed.
        resume (bool, optional): continue ``<path>.incomplete``. Defaults to ``True``.
        overwrite (bool, optional): replace an existing dataset at ``path``.
        progress (bool, optional): show a tqdm bar with frames/s.
        make_env (callable, optional): env factory with the signature of
            ``dlam.envs.make_robosuite_env`` (default: that one).
        make_expert (callable, optional): ``make_expert(task, env) -> policy`` (default:
            :func:`dlam.envs.robosuite_expert_success.make_expert`).

    Returns:
        The dataset path.

    Raises:
        ValueError: on a task without an expert (the message lists the valid ones).
        ImportError: without the ``libero`` extra (robosuite), with the install command.
    """
    path = Path(path)
    if _finished(path, overwrite):
        return path
    default_env, default_expert, episode_steps = _robosuite_parts()
    make_env, make_expert = make_env or default_env, make_expert or default_expert
    unknown = [t for t in tasks or () if t not in episode_steps]
    if unknown:
        raise ValueError(
            f"No robosuite expert for tasks {unknown}; tasks with an expert: {list(episode_steps)}."
        )
    tasks = list(episode_steps) if tasks is None else list(tasks)
    steps = (
        {t: episode_steps[t] for t in tasks}
        if max_episode_steps is None
        else dict.fromkeys(tasks, int(max_episode_steps))
    )

    def env_for(task: str, episode: int, rollout_seed: int) -> Any:
        return make_env(
            task,
            cameras=tuple(cameras),
            resolution=resolution,
            max_episode_steps=steps[task],
            terminate_on_success=terminate_on_success,
            seed=rollout_seed,
        )

    def expert_for(task: str, env: Any, rollout_seed: int) -> Any:
        return make_expert(task, env)

    return collect_expert_rollouts(
        path,
        ExpertSource("robosuite", env_for, expert_for),
        tasks=tasks,
        episodes_per_task=episodes_per_task,
        cameras=cameras,
        resolution=resolution,
        max_episode_steps=steps,
        fps=fps,
        seed=seed,
        heldout_fraction=heldout_fraction,
        split_seed=split_seed,
        resume=resume,
        overwrite=overwrite,
        progress=progress,
        info={"terminate_on_success": terminate_on_success},
    )


def _collect_metaworld_cfg(cfg: DictConfig, **run: Any) -> Path:
    data = cfg.data
    return collect_metaworld(
        data.path,
        tasks=None if data.tasks is None else list(data.tasks),
        episodes_per_task=data.episodes_per_task,
        cameras=list(data.cameras),
        resolution=data.resolution,
        max_episode_steps=data.max_episode_steps,
        action_noise_std=data.action_noise_std,
        terminate_on_success=data.terminate_on_success,
        seed=data.seed,
        fps=data.fps,
        heldout_fraction=data.heldout_fraction,
        split_seed=data.split_seed,
        **run,
    )


def _collect_robosuite_cfg(cfg: DictConfig, **run: Any) -> Path:
    data = cfg.data
    return collect_robosuite(
        data.path,
        tasks=None if data.tasks is None else list(data.tasks),
        episodes_per_task=data.episodes_per_task,
        cameras=list(data.cameras),
        resolution=data.resolution,
        max_episode_steps=data.max_episode_steps,
        terminate_on_success=data.terminate_on_success,
        seed=data.seed,
        fps=data.fps,
        heldout_fraction=data.heldout_fraction,
        split_seed=data.split_seed,
        **run,
    )


def _import_cfg(importer: Callable[..., Any], options: Sequence[str]):
    def collect(cfg: DictConfig, **run: Any) -> Path:
        data = cfg.data
        if data.src is None:
            raise ValueError(f"data={data.source} needs data.src (the folder to import).")
        path = Path(data.path)
        if _finished(path, run["overwrite"]):
            return path
        values = OmegaConf.to_container(data, resolve=True)
        report = importer(
            data.src,
            path,
            resume=run["resume"],
            overwrite=run["overwrite"],
            progress=run["progress"],
            **{name: values[name] for name in options},
        )
        return report.path

    return collect


#: Data source name (``data.source``) -> collection function ``(cfg, **run) -> Path``.
SOURCES: dict[str, Callable[..., Path]] = {
    "metaworld": _collect_metaworld_cfg,
    "robosuite": _collect_robosuite_cfg,
    "video_folder": _import_cfg(
        import_video_folder,
        ("resolution", "camera", "fps", "crop", "heldout_fraction", "split_seed"),
    ),
    "lerobot": _import_cfg(
        import_lerobot,
        ("resolution", "video_keys", "crop", "with_actions", "heldout_fraction", "split_seed"),
    ),
}


def run(cfg: DictConfig, **factories: Any) -> Path:
    """Builds the dataset described by ``cfg`` (the composed ``collect`` config).

    Args:
        cfg (DictConfig): ``data`` (a ``configs/data`` group), ``resume``, ``overwrite``,
            ``progress``.
        **factories: factory overrides of the source: ``make_env`` / ``make_policy``
            (MetaWorld), ``make_env`` / ``make_expert`` (robosuite).

    Returns:
        The dataset path.
    """
    source = cfg.data.source
    if source not in SOURCES:
        raise ValueError(f"Unknown data.source {source!r}; valid sources: {sorted(SOURCES)}.")
    options = {"resume": cfg.resume, "overwrite": cfg.overwrite, "progress": cfg.progress}
    return SOURCES[source](cfg, **options, **factories)


@hydra.main(version_base=None, config_path=CONFIG_PATH, config_name="collect")
def main(cfg: DictConfig) -> None:
    """Hydra entry point of ``python -m dlam.recipes.collect``."""
    path = run(cfg)
    logger.info("Dataset ready at %s.", path.resolve())


if __name__ == "__main__":
    main()
