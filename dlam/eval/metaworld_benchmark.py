"""The MetaWorld policy benchmark: per-task success, tier means and their macro average (the
paper's Table 1 layout) over MT50, MT10 or named tasks.

Episode ``e`` of every task runs with env seed ``preset seed + seed_stride * e``
(:mod:`dlam.eval.policy_protocol`); the first ``num_videos`` episodes over all tasks are recorded
as ``videos/<task>_ep<e>.mp4``. Episodes run in worker processes when ``num_workers >= 2``.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from typing import Any

from dlam.envs import METAWORLD_PRESETS, metaworld_instruction
from dlam.eval.policy_benchmark import EpisodePlan, PolicyBenchmark, run_policy_benchmark
from dlam.eval.policy_protocol import (
    SUITES,
    TaskResult,
    get_protocol,
    render_policy_table,
    summarize_policy_results,
)
from dlam.eval.policy_rollout import EpisodeJob, init_policy_worker, run_episode
from dlam.training.policy import LoadedPolicy

__all__ = ["MetaWorldBenchmark", "evaluate_policy"]


class MetaWorldBenchmark(PolicyBenchmark):
    """MetaWorld tasks under a :data:`~dlam.eval.policy_protocol.POLICY_PROTOCOLS` protocol.

    Keyword Args:
        protocol: the protocol name.
        suite: ``"mt50"`` or ``"mt10"`` (ignored when ``tasks`` is given).
        tasks: explicit task names.
        episodes_per_task, max_episode_steps, replan_every: override the protocol's values
            (``None``: the protocol's; re-planning then falls back to the policy's own).

    Raises:
        ValueError: an unknown protocol.
    """

    name = "metaworld"
    config_keys = (
        "protocol",
        "suite",
        "tasks",
        "episodes_per_task",
        "max_episode_steps",
        "replan_every",
    )
    min_worker_processes = 2
    init_worker = staticmethod(init_policy_worker)
    run_episode = staticmethod(run_episode)

    def __init__(
        self,
        *,
        protocol: str,
        suite: str | None,
        tasks: Sequence[str] | None,
        episodes_per_task: int | None,
        max_episode_steps: int | None,
        replan_every: int | None,
    ) -> None:
        self.protocol = protocol
        self.spec = get_protocol(protocol)
        env_preset = METAWORLD_PRESETS[self.spec.env_preset]
        self.seed = env_preset["seed"]
        self.suite, self.tasks = suite, tasks
        self.episodes = episodes_per_task or self.spec.episodes_per_task
        self.max_steps = max_episode_steps or env_preset["max_episode_steps"]
        self.replan_every = replan_every or self.spec.replan_every

    def _task_list(self) -> list[str]:
        if self.tasks:
            return list(self.tasks)
        if self.suite not in SUITES:
            raise ValueError(
                f"suite={self.suite!r}; expected one of {sorted(SUITES)} (or pass tasks=[...])"
            )
        return list(SUITES[self.suite])

    def plan(self, policy: LoadedPolicy, *, num_videos: int) -> EpisodePlan:
        """``episodes_per_task`` episodes per task; the first ``num_videos`` over all tasks are
        recorded."""
        task_list = self._task_list()
        known = policy.config.instructions
        unknown = [t for t in task_list if metaworld_instruction(t) not in known]
        if unknown:
            raise ValueError(
                f"the policy at {policy.path} was not trained on the instructions of tasks "
                f"{unknown} (it knows {len(known)}: {list(known)[:5]}...); evaluate tasks its "
                "dataset covers"
            )
        episodes = self.episodes
        jobs = [
            EpisodeJob(
                task=task,
                episode=episode,
                seed=self.seed + self.spec.seed_stride * episode,
                env_preset=self.spec.env_preset,
                max_steps=self.max_steps,
                record=t * episodes + episode < num_videos,
            )
            for t, task in enumerate(task_list)
            for episode in range(episodes)
        ]
        tasks = [
            (task, list(range(t * episodes, (t + 1) * episodes)))
            for t, task in enumerate(task_list)
        ]
        return EpisodePlan(jobs, tasks)

    def video_name(self, job: EpisodeJob) -> str:
        return f"{job.task}_ep{job.episode}.mp4"

    def describe(self, job: EpisodeJob) -> str:
        return f"episode {job.episode}"

    def label(self, job: EpisodeJob) -> str:
        return job.task

    def settings(self, replan_every: int) -> dict[str, Any]:
        return {
            "env_preset": self.spec.env_preset,
            "episodes_per_task": self.episodes,
            "max_episode_steps": self.max_steps,
            "replan_every": replan_every,
        }

    def summarize(self, results: Sequence[TaskResult], plan: EpisodePlan) -> dict[str, Any]:
        """:func:`~dlam.eval.policy_protocol.summarize_policy_results` (tiers, macro average)."""
        return summarize_policy_results(results)

    def render(self, summary: Mapping[str, Any], *, name: str, replan_every: int) -> str:
        return render_policy_table(summary, name=name)


def evaluate_policy(
    checkpoint: str | os.PathLike,
    output_dir: str | os.PathLike,
    *,
    protocol: str = "alam",
    suite: str | None = "mt50",
    tasks: Sequence[str] | None = None,
    episodes_per_task: int | None = None,
    max_episode_steps: int | None = None,
    replan_every: int | None = None,
    **run_options: Any,
) -> dict[str, Any]:
    """Roll the policy on every MetaWorld task and write ``results.json`` (protocol, per-task
    successes with Wilson 95 % intervals and crash reasons, tier means, macro average),
    ``results.md`` (Table 1 layout plus per-task rows) and videos.

    Args:
        checkpoint: a policy checkpoint (see :func:`~dlam.training.load_policy`).
        output_dir: where results go.

    Keyword Args:
        protocol, suite, tasks, episodes_per_task, max_episode_steps, replan_every: of
            :class:`MetaWorldBenchmark`.
        **run_options: of :func:`~dlam.eval.policy_benchmark.run_policy_benchmark`
            (``num_videos``, ``num_workers`` (``1``: in this process), ``episode_timeout_s``,
            ``precision``, ``compile_actor``, ``progress``).

    Returns:
        The results dict written to ``results.json``.

    Raises:
        ValueError: an unknown protocol, suite or precision; a task whose instruction is not in
            the policy's instruction table.
    """
    benchmark = MetaWorldBenchmark(
        protocol=protocol,
        suite=suite,
        tasks=tasks,
        episodes_per_task=episodes_per_task,
        max_episode_steps=max_episode_steps,
        replan_every=replan_every,
    )
    return run_policy_benchmark(benchmark, checkpoint, output_dir, **run_options)
