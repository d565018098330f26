"""Scripted-expert rollouts into an episode dataset: the loop every simulator source shares.

A simulator (MetaWorld, robosuite, LIBERO) is an :class:`ExpertSource`: a name and two
factories, one building a fresh env for an episode and one building the expert policy for that
env. :func:`collect_expert_rollouts` runs every ``(task, episode)`` pair in a fresh env seeded
by :func:`episode_seed`, writes each rollout with :class:`~dlam.data.EpisodeDatasetWriter`
(through :func:`~dlam.data.episode_from_rollout`) and resumes an interrupted run after its last
complete episode.

Every episode is kept, successful or not: its outcome is the episode record's ``success``
(``("next", "success")`` of the rollout, any step), so readers can filter on it; the number of
failed episodes is logged and stored in ``metadata["info"]["failed_episodes"]``. A source that
can describe its env's rendering records it in ``metadata["render"]`` (checked to be the same
for every episode, also across a resume).
"""

from __future__ import annotations

import logging
import time
import zlib
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from tqdm.auto import tqdm

from dlam.data.rollouts import episode_from_rollout
from dlam.data.writer import EpisodeDatasetWriter

__all__ = ["ExpertSource", "collect_expert_rollouts", "episode_seed"]

logger = logging.getLogger(__name__)


def episode_seed(seed: int, task: str, episode: int) -> int:
    """Seed of one rollout: fixed by (seed, task, episode), so resumed runs reproduce it."""
    return (seed * 1_000_003 + zlib.crc32(task.encode()) + 7919 * episode) % 2**31


@dataclass(frozen=True)
class ExpertSource:
    """Where the rollouts of one simulator come from.

    Attributes:
        name: the source name; episode ``e`` of ``task`` is recorded with source id
            ``"<name>/<task>/<e>"`` (what resuming skips) and ``metadata["info"]["source"]``
            is ``name``.
        make_env: ``make_env(task, episode, seed) -> EnvBase``: a fresh env for one episode,
            already seeded with ``seed`` (:func:`episode_seed`) and rendering the dataset's
            cameras at its resolution under ``("observation", "image", <camera>)``; it must
            end episodes by itself (step limit) and is closed after the episode. ``episode``
            lets a source pick per-episode settings (e.g. a LIBERO init state).
        make_policy: ``make_policy(task, env, seed) -> policy``: the expert acting in ``env``
            (any callable ``env.rollout`` accepts, usually a
            :class:`~tensordict.nn.TensorDictModuleBase` writing ``action``).
        describe_render: ``describe_render(env) -> dict``: the render description of a built
            env (``metadata["render"]``, :mod:`dlam.data.format`), e.g.
            :func:`dlam.envs.metaworld.describe_metaworld_render`; ``None`` records none
            (fake envs). Every episode's env must describe the same as the first, but for the
            camera poses of another task's scene (see
            :meth:`~dlam.data.EpisodeDatasetWriter.set_render`).
    """

    name: str
    make_env: Callable[[str, int, int], Any]
    make_policy: Callable[[str, Any, int], Any]
    describe_render: Callable[[Any], Mapping[str, Any]] | None = None


def collect_expert_rollouts(
    path: str | Path,
    source: ExpertSource,
    *,
    tasks: Sequence[str],
    episodes_per_task: int,
    cameras: Sequence[str],
    resolution: int,
    max_episode_steps: int | Mapping[str, int],
    fps: float,
    seed: int = 0,
    heldout_fraction: float = 0.1,
    split_seed: int = 0,
    resume: bool = True,
    overwrite: bool = False,
    progress: bool = True,
    info: Mapping[str, Any] | None = None,
) -> Path:
    """Rolls ``source``'s experts for every task and writes every episode into a dataset.

    Episodes run task by task, in order; episode ``e`` of ``task`` runs in a fresh env seeded
    with ``episode_seed(seed, task, e)`` for at most its task's ``max_episode_steps``.

    Stored per frame ``t`` (the observation action ``t`` was taken from; see
    :func:`~dlam.data.episode_from_rollout`): ``("observation", "image", <camera>)`` uint8
    ``[T, 3, H, W]``, ``action`` float32 ``[T, A]``, ``("observation", "state")`` float32
    ``[T, S]`` when the env writes it; per episode: task, instruction, success, source id.

    Args:
        path: dataset directory to write.
        source: the :class:`ExpertSource`.

    Keyword Args:
        tasks: task names (checked by the caller).
        episodes_per_task: episodes per task (>= 1).
        cameras: cameras the env renders, in dataset order.
        resolution: square frame size the env renders at.
        max_episode_steps: rollout length, or ``{task: length}``.
        fps: frame rate written to the metadata.
        seed: base seed of :func:`episode_seed`. Defaults to ``0``.
        heldout_fraction: held-out fraction, stratified per task. Defaults to ``0.1``.
        split_seed: split seed. Defaults to ``0``.
        resume: continue ``<path>.incomplete``. Defaults to ``True``.
        overwrite: replace an existing dataset at ``path``. Defaults to ``False``.
        progress: show a tqdm bar with frames/s. Defaults to ``True``.
        info: provenance stored in ``metadata["info"]`` (with ``source``, ``tasks``,
            ``episodes_per_task``, ``max_episode_steps``, ``seed`` and ``failed_episodes``
            added).

    Returns:
        The dataset path.

    Raises:
        ValueError: nothing to collect (no task, or fewer than one episode per task), or a
            step-limit mapping without one of the tasks.
    """
    path = Path(path)
    tasks = list(tasks)
    if episodes_per_task < 1 or not tasks:
        raise ValueError(
            f"Nothing to collect: {len(tasks)} tasks x {episodes_per_task} episodes per task."
        )
    if isinstance(max_episode_steps, Mapping):
        missing = [t for t in tasks if t not in max_episode_steps]
        if missing:
            raise ValueError(f"max_episode_steps {dict(max_episode_steps)} lacks tasks {missing}.")
        steps = {t: int(max_episode_steps[t]) for t in tasks}
    else:
        steps = dict.fromkeys(tasks, int(max_episode_steps))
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
            "source": source.name,
            "tasks": tasks,
            "episodes_per_task": episodes_per_task,
            "max_episode_steps": max_episode_steps
            if not isinstance(max_episode_steps, Mapping)
            else steps,
            "seed": seed,
            **(info or {}),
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
            source_id = f"{source.name}/{task}/{episode}"
            if source_id in done:
                continue
            rollout_seed = episode_seed(seed, task, episode)
            env = source.make_env(task, episode, rollout_seed)
            try:
                if source.describe_render is not None:
                    writer.set_render(source.describe_render(env), task=task)
                policy = source.make_policy(task, env, rollout_seed)
                rollout = env.rollout(steps[task], policy, break_when_any_done=True)
            finally:
                env.close()
            writer.add_episode(
                **episode_from_rollout(rollout, cameras), task=task, source=source_id
            )
            frames += rollout.shape[0]
            bar.update()
            bar.set_postfix(frames_per_s=f"{frames / (time.perf_counter() - start):.1f}")
    except BaseException as err:
        writer.abort(type(err).__name__)
        raise
    finally:
        bar.close()
    failed = [e.source for e in writer.episodes if e.success is False]
    writer.info["failed_episodes"] = len(failed)
    if failed:
        logger.warning(
            "%d of %d expert episodes did not succeed (kept, with success=false): %s",
            len(failed),
            len(writer.episodes),
            failed[:10],
        )
    return writer.close()
