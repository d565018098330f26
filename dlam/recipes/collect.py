"""Build an episode dataset: MetaWorld, robosuite or LIBERO expert rollouts, or an import of
video / LeRobot data.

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
    # LIBERO-Object (or libero_spatial) pick-and-place experts, all 10 tasks (libero extra)
    MUJOCO_GL=osmesa python -m dlam.recipes.collect data=libero data.path=data/libero_object
    python -m dlam.recipes.collect data=libero data.suite=libero_spatial data.task_ids=[0,1] \\
        data.episodes_per_task=2 data.path=data/spatial_small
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
    "LIBERO_EXPERT_SUITES",
    "LIBERO_FPS",
    "ROBOSUITE_FPS",
    "SOURCES",
    "collect_libero",
    "collect_metaworld",
    "collect_robosuite",
    "episode_seed",
    "libero_task_name",
    "main",
    "run",
]


logger = logging.getLogger(__name__)

#: Frame rate of robosuite rollouts: one frame per control step at robosuite's default 20 Hz.
ROBOSUITE_FPS = 20.0
#: Frame rate of LIBERO rollouts: one frame per control step (LIBERO controls at 20 Hz).
LIBERO_FPS = 20.0
#: The LIBERO suites with a scripted expert (:class:`dlam.envs.LiberoPickPlaceExpert`).
LIBERO_EXPERT_SUITES: tuple[str, ...] = ("libero_object", "libero_spatial")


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
    action_noise_hold_steps: int = 1,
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
        action_noise_hold_steps (int, optional): steps each noise draw is held for (1: white
            noise; see :class:`dlam.envs.MetaWorldExpertPolicy`).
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
        return make_policy(
            task,
            noise_std=action_noise_std,
            noise_hold_steps=action_noise_hold_steps,
            seed=rollout_seed,
        )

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
        info={
            "action_noise_std": action_noise_std,
            "action_noise_hold_steps": action_noise_hold_steps,
            "terminate_on_success": terminate_on_success,
        },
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


def libero_task_name(suite: str, task_id: int) -> str:
    """The dataset task name of a LIBERO task: ``"<suite>/<task_id>"`` (e.g. ``"libero_object/3"``).

    The same key as the LIBERO policy-evaluation results
    (:func:`dlam.eval.libero_protocol.libero_task_key`); the task's language is the episode's
    instruction.
    """
    return f"{suite}/{task_id}"


def _libero_parts() -> tuple[Callable[..., Any], Callable[..., Any], Mapping[str, Any]]:
    from dlam.envs.libero import LIBERO_PRESETS, make_libero_env
    from dlam.envs.libero_experts import LiberoPickPlaceExpert

    return make_libero_env, LiberoPickPlaceExpert.from_env, LIBERO_PRESETS


def collect_libero(
    path: str | Path,
    *,
    suite: str = "libero_object",
    task_ids: Sequence[int] | None = None,
    episodes_per_task: int = 10,
    cameras: Sequence[str] = ("agentview", "robot0_eye_in_hand"),
    resolution: int = 64,
    render_size: int | None = None,
    preset: str = "default",
    init_states: str = "fixed",
    max_episode_steps: int | None = None,
    seed: int = 0,
    fps: float = LIBERO_FPS,
    heldout_fraction: float = 0.1,
    split_seed: int = 0,
    resume: bool = True,
    overwrite: bool = False,
    progress: bool = True,
    make_env: Callable[..., Any] | None = None,
    make_expert: Callable[[Any], Any] | None = None,
) -> Path:
    """Rolls the LIBERO pick-and-place expert over a suite's tasks into a dataset.

    The same loop and layout as :func:`collect_metaworld`. Episode ``e`` of task ``i`` runs in
    a fresh :class:`~dlam.envs.LiberoTaskEnv` built with the ``preset``'s settings (the
    ``default`` preset: fast rendering, soft resets, the 10-step dummy-action wait), seeded
    with ``episode_seed(seed, task, e)`` and started from the task's fixed init state
    ``e % num_init_states`` (50 per task: episodes ``0 .. 49`` are the 50 init states of the
    evaluation protocols) or, with ``init_states="sampled"``, from a placement that LIBERO
    draws from the task's BDDL regions with that seed (policy demonstrations that leave the
    evaluation's init states unseen), driven by :class:`~dlam.envs.LiberoPickPlaceExpert`.
    LIBERO ends an episode at its first success (``terminated``; as ``collect_robosuite``'s default
    ``terminate_on_success=True``) or at the step limit (``truncated``).

    Tasks are named ``"<suite>/<task_id>"`` (:func:`libero_task_name`, the key of the LIBERO
    evaluation results); each episode's instruction is its task's language instruction
    (``"pick up the alphabet soup and place it in the basket"``), also listed in
    ``metadata["info"]["instructions"]``. Stored per frame: the cameras uint8
    ``[T, 3, H, W]`` (rotated the right way up), ``action`` float32 ``[T, 7]`` (OSC delta
    pose + gripper), ``("observation", "state")`` float32 ``[T, 8]``. The expert reads
    privileged keys (``("observation", "object_pose" | "object_grasped", <name>)``, named
    per task); they are not stored (:func:`~dlam.data.episode_from_rollout` keeps only the
    cameras, actions, state, success and instruction), so episodes of every task stack.

    Args:
        path (str or Path): dataset directory to write.

    Keyword Args:
        suite (str, optional): a suite with an expert, :data:`LIBERO_EXPERT_SUITES`.
            Defaults to ``"libero_object"``.
        task_ids (sequence of int, optional): task ids in the suite; all (10) by default.
        episodes_per_task (int, optional): episodes per task. Defaults to ``10``.
        cameras (sequence of str, optional): cameras to render, from
            :data:`dlam.envs.LIBERO_CAMERAS`. Defaults to agentview and the wrist camera.
        resolution (int, optional): square frame size. Defaults to ``64``.
        render_size (int, optional): rendered frame size, resized to ``resolution``;
            ``None``: render at ``resolution`` (fastest).
        preset (str, optional): the :data:`dlam.envs.LIBERO_PRESETS` entry giving the render
            switches, the wait and the step limits. Defaults to ``"default"``.
        init_states (str, optional): ``"fixed"`` (episode ``e`` from init state
            ``e % num_init_states``) or ``"sampled"`` (a fresh seeded placement per episode).
            Defaults to ``"fixed"``.
        max_episode_steps (int, optional): policy steps per episode; ``None``: the preset's
            limit for the suite (``default``: 280 for Object, 220 for Spatial; the expert
            needs 110-170 on average).
        seed (int, optional): base seed. Defaults to ``0``.
        fps (float, optional): frame rate written to the metadata (20 Hz control).
        heldout_fraction (float, optional): held-out fraction, stratified per task.
        split_seed (int, optional): split seed.
        resume (bool, optional): continue ``<path>.incomplete``. Defaults to ``True``.
        overwrite (bool, optional): replace an existing dataset at ``path``.
        progress (bool, optional): show a tqdm bar with frames/s.
        make_env (callable, optional): env factory with the signature of
            ``dlam.envs.make_libero_env`` (default: that one); it gets ``privileged=True``.
        make_expert (callable, optional): ``make_expert(env) -> policy`` (default:
            ``LiberoPickPlaceExpert.from_env``).

    Returns:
        The dataset path.

    Raises:
        ValueError: on an unknown suite, preset or ``init_states``, a suite without an expert,
            or a task id outside the suite (the messages list the valid values).
        ImportError: without the ``libero`` extra, with the install command (raised before
            anything is written). LiberoSetupError: if its set-up step has not been run.
    """
    path = Path(path)
    if _finished(path, overwrite):
        return path
    from dlam.envs.libero import LIBERO_SUITES, libero_suite_tasks

    if suite not in LIBERO_SUITES:
        raise ValueError(f"Unknown LIBERO suite {suite!r}; valid suites: {list(LIBERO_SUITES)}.")
    if suite not in LIBERO_EXPERT_SUITES:
        raise ValueError(
            f"No LIBERO expert for suite {suite!r} (its tasks are not all one pick-and-place); "
            f"suites with an expert: {list(LIBERO_EXPERT_SUITES)}."
        )
    if init_states not in ("fixed", "sampled"):
        raise ValueError(f"init_states must be 'fixed' or 'sampled', got {init_states!r}.")
    n_tasks = LIBERO_SUITES[suite]
    ids = list(range(n_tasks)) if task_ids is None else [int(t) for t in task_ids]
    bad = [t for t in ids if not 0 <= t < n_tasks]
    if bad or len(set(ids)) != len(ids):
        raise ValueError(
            f"task_ids must be distinct ids in [0, {n_tasks}) for {suite!r}, got {list(task_ids)}."
        )
    default_env, default_expert, presets = _libero_parts()
    if preset not in presets:
        raise ValueError(f"Unknown LIBERO preset {preset!r}; valid presets: {list(presets)}.")
    make_env, make_expert = make_env or default_env, make_expert or default_expert
    settings = dict(presets[preset])
    limit = settings.pop("max_episode_steps")
    steps = int(limit[suite] if max_episode_steps is None else max_episode_steps)
    settings.update(
        cameras=tuple(cameras),
        resolution=resolution,
        render_size=resolution if render_size is None else render_size,
        init_state_mode=init_states,
        privileged=True,
    )
    settings.pop("init_state_id", None)
    settings.pop("seed", None)
    # the language of every task; checks the extra and its set-up before anything is written
    languages = libero_suite_tasks(suite)
    task_of = {libero_task_name(suite, t): t for t in ids}

    def env_for(task: str, episode: int, rollout_seed: int) -> Any:
        env = make_env(suite, task_of[task], max_episode_steps=steps, seed=rollout_seed, **settings)
        if init_states == "fixed":
            env.set_init_state_id(episode % env.num_init_states)
        return env

    def expert_for(task: str, env: Any, rollout_seed: int) -> Any:
        return make_expert(env)

    return collect_expert_rollouts(
        path,
        ExpertSource("libero", env_for, expert_for),
        tasks=list(task_of),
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
        info={
            "suite": suite,
            "preset": preset,
            "render_size": settings["render_size"],
            "init_state": (
                "episode % num_init_states" if init_states == "fixed" else "sampled (seeded)"
            ),
            "instructions": {name: languages[t] for name, t in task_of.items()},
        },
    )


def _rollout_options(data: DictConfig) -> dict[str, Any]:
    """The keyword arguments every simulator collection takes from the ``data`` group."""
    return {
        "episodes_per_task": data.episodes_per_task,
        "cameras": list(data.cameras),
        "resolution": data.resolution,
        "max_episode_steps": data.max_episode_steps,
        "seed": data.seed,
        "fps": data.fps,
        "heldout_fraction": data.heldout_fraction,
        "split_seed": data.split_seed,
    }


def _optional_list(value: Any) -> list | None:
    return None if value is None else list(value)


def _collect_metaworld_cfg(cfg: DictConfig, **run: Any) -> Path:
    data = cfg.data
    return collect_metaworld(
        data.path,
        tasks=_optional_list(data.tasks),
        action_noise_std=data.action_noise_std,
        action_noise_hold_steps=data.action_noise_hold_steps,
        terminate_on_success=data.terminate_on_success,
        **_rollout_options(data),
        **run,
    )


def _collect_robosuite_cfg(cfg: DictConfig, **run: Any) -> Path:
    data = cfg.data
    return collect_robosuite(
        data.path,
        tasks=_optional_list(data.tasks),
        terminate_on_success=data.terminate_on_success,
        **_rollout_options(data),
        **run,
    )


def _collect_libero_cfg(cfg: DictConfig, **run: Any) -> Path:
    data = cfg.data
    return collect_libero(
        data.path,
        suite=data.suite,
        task_ids=_optional_list(data.task_ids),
        render_size=data.render_size,
        preset=data.preset,
        init_states=data.init_states,
        **_rollout_options(data),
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
    "libero": _collect_libero_cfg,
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
            (MetaWorld), ``make_env`` / ``make_expert`` (robosuite, LIBERO).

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
