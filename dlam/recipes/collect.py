"""Build an episode dataset: MetaWorld expert rollouts, or an import of video / LeRobot data.

Examples::

    # all 50 MT50 tasks x 10 episodes, cameras corner2 + gripperPOV at 64x64 (resumes on rerun)
    MUJOCO_GL=osmesa python -m dlam.recipes.collect
    # a quick subset with action noise
    python -m dlam.recipes.collect data.tasks=[reach,door-open] data.episodes_per_task=2 \\
        data.action_noise_std=0.1 data.path=data/mw_small
    # a folder of videos, or a local LeRobot dataset
    python -m dlam.recipes.collect data=video_folder data.src=/videos data.path=data/videos
    python -m dlam.recipes.collect data=lerobot data.src=/lerobot/pusht data.path=data/pusht
"""

from __future__ import annotations

import logging
import time
import zlib
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import hydra
from omegaconf import DictConfig, OmegaConf
from tqdm.auto import tqdm

from dlam.data import (
    EpisodeDatasetWriter,
    episode_from_rollout,
    import_lerobot,
    import_video_folder,
)
from dlam.data.format import read_metadata
from dlam.recipes import CONFIG_PATH

__all__ = ["SOURCES", "collect_metaworld", "episode_seed", "main", "run"]


logger = logging.getLogger(__name__)


def episode_seed(seed: int, task: str, episode: int) -> int:
    """Seed of one rollout: fixed by (seed, task, episode), so resumed runs reproduce it."""
    return (seed * 1_000_003 + zlib.crc32(task.encode()) + 7919 * episode) % 2**31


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
    after its last complete episode.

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
    if episodes_per_task < 1 or not tasks:
        raise ValueError(
            f"Nothing to collect: {len(tasks)} tasks x {episodes_per_task} episodes per task."
        )
    writer = EpisodeDatasetWriter(
        path,
        cameras=list(cameras),
        resolution=resolution,
        fps=fps,
        heldout_fraction=heldout_fraction,
        split_seed=split_seed,
        resume=resume,
        overwrite=overwrite,
        info={
            "source": "metaworld",
            "tasks": list(tasks),
            "episodes_per_task": episodes_per_task,
            "max_episode_steps": max_episode_steps,
            "action_noise_std": action_noise_std,
            "terminate_on_success": terminate_on_success,
            "seed": seed,
        },
    )
    done = writer.sources
    jobs = [(t, e) for t in tasks for e in range(episodes_per_task)]
    frames, start = 0, time.perf_counter()
    bar = tqdm(
        total=len(jobs), initial=len(done), unit="episode", disable=not progress, desc="collect"
    )
    try:
        for task, episode in jobs:
            source = f"metaworld/{task}/{episode}"
            if source in done:
                continue
            rollout_seed = episode_seed(seed, task, episode)
            env = make_env(
                task,
                cameras=tuple(cameras),
                resolution=resolution,
                max_episode_steps=max_episode_steps,
                seed=rollout_seed,
                terminate_on_success=terminate_on_success,
            )
            try:
                policy = make_policy(task, noise_std=action_noise_std, seed=rollout_seed)
                rollout = env.rollout(max_episode_steps, policy, break_when_any_done=True)
            finally:
                env.close()
            writer.add_episode(**episode_from_rollout(rollout, cameras), task=task, source=source)
            frames += rollout.shape[0]
            bar.update()
            bar.set_postfix(frames_per_s=f"{frames / (time.perf_counter() - start):.1f}")
    except BaseException as err:
        writer.abort(type(err).__name__)
        raise
    finally:
        bar.close()
    return writer.close()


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
        **factories: ``make_env`` / ``make_policy`` overrides for the MetaWorld source.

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
