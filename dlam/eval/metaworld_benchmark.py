"""The MetaWorld policy benchmark: per-task success, tier means and their macro average (the
paper's Table 1 layout) over MT50, MT10 or named tasks.

Episode ``e`` of every task runs with env seed ``preset seed + seed_stride * e``
(:mod:`dlam.eval.policy_protocol`); the first ``num_videos`` episodes over all tasks are recorded
as ``videos/<task>_ep<e>.mp4``. Episodes run in worker processes when ``num_workers >= 2``.

The env's render settings (camera poses) are the protocol's env preset's unless ``env_preset``
names another preset, or ``"trained"``: the preset the policy's data were collected under
(``collect data.env_preset=<name>``, recorded in the checkpoint's render description); the
protocol's seed, episodes, step limit and re-planning stay the protocol's either way.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from typing import Any

from dlam.envs import METAWORLD_PRESETS, make_metaworld_env_from_preset, metaworld_instruction
from dlam.envs.metaworld import describe_metaworld_render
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

__all__ = ["TRAINED_ENV_PRESET", "MetaWorldBenchmark", "evaluate_policy"]

#: ``env_preset`` value that evaluates in the preset the policy's data were collected under.
TRAINED_ENV_PRESET = "trained"


class MetaWorldBenchmark(PolicyBenchmark):
    """MetaWorld tasks under a :data:`~dlam.eval.policy_protocol.POLICY_PROTOCOLS` protocol.

    Keyword Args:
        protocol: the protocol name.
        suite: ``"mt50"`` or ``"mt10"`` (ignored when ``tasks`` is given).
        tasks: explicit task names.
        episodes_per_task, max_episode_steps, replan_every: override the protocol's values
            (``None``: the protocol's; re-planning then falls back to the policy's own).
        env_preset: the :data:`~dlam.envs.METAWORLD_PRESETS` entry the envs are built from
            (camera poses and the other render settings; ``terminate_on_success`` too), or
            ``"trained"``: the preset recorded in the policy's render description. ``None``:
            the protocol's. Seeds, step limit and episodes stay the protocol's.

    Raises:
        ValueError: an unknown protocol or env preset.
    """

    name = "metaworld"
    config_keys = (
        "protocol",
        "suite",
        "tasks",
        "episodes_per_task",
        "max_episode_steps",
        "replan_every",
        "env_preset",
    )
    min_worker_processes = 2
    render_remedy = (
        "Collect the data under the protocol's env preset (python -m dlam.recipes.collect "
        "data.env_preset={preset}) and retrain, or evaluate in the preset the data were "
        "collected under (env_preset=trained)."
    )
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
        env_preset: str | None = None,
    ) -> None:
        if env_preset not in (None, TRAINED_ENV_PRESET) and env_preset not in METAWORLD_PRESETS:
            raise ValueError(
                f"env_preset={env_preset!r}; expected null (the protocol's), "
                f"{TRAINED_ENV_PRESET!r} or one of {list(METAWORLD_PRESETS)}"
            )
        self.protocol = protocol
        self.spec = get_protocol(protocol)
        protocol_env = METAWORLD_PRESETS[self.spec.env_preset]
        self.seed = protocol_env["seed"]
        self.suite, self.tasks = suite, tasks
        self.episodes = episodes_per_task or self.spec.episodes_per_task
        self.max_steps = max_episode_steps or protocol_env["max_episode_steps"]
        self.replan_every = replan_every or self.spec.replan_every
        self.env_preset = env_preset
        self._used_preset = self.spec.env_preset if env_preset is None else env_preset

    def _resolve_env_preset(self, policy: LoadedPolicy) -> str:
        """The env preset the episodes run in (``"trained"`` resolved from ``policy``)."""
        if self.env_preset != TRAINED_ENV_PRESET:
            return self._used_preset
        render = policy.render or {}
        preset = render.get("preset")
        if render.get("simulator") != "metaworld" or preset not in METAWORLD_PRESETS:
            raise ValueError(
                f"env_preset={TRAINED_ENV_PRESET!r}, but the policy at {policy.path} records no "
                f"MetaWorld env preset of its data (render description: simulator "
                f"{render.get('simulator')!r}, preset {preset!r}; valid presets "
                f"{list(METAWORLD_PRESETS)}): name the preset (env_preset=<name>) or re-collect "
                "the data, which records it"
            )
        self._used_preset = preset
        return preset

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
        env_preset = self._resolve_env_preset(policy)
        jobs = [
            EpisodeJob(
                task=task,
                episode=episode,
                seed=self.seed + self.spec.seed_stride * episode,
                env_preset=env_preset,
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

    def render_description(self, policy: LoadedPolicy) -> dict[str, Any]:
        """:func:`~dlam.envs.metaworld.describe_metaworld_render` of the first task's env, built
        as the episodes build theirs (never stepped)."""
        preset = self._resolve_env_preset(policy)
        env = make_metaworld_env_from_preset(
            preset,
            self._task_list()[0],
            cameras=list(policy.config.views),
            resolution=policy.config.image_size,
            max_episode_steps=self.max_steps,
            seed=self.seed,
        )
        try:
            return describe_metaworld_render(env, preset=preset)
        finally:
            env.close()

    def video_name(self, job: EpisodeJob) -> str:
        return f"{job.task}_ep{job.episode}.mp4"

    def describe(self, job: EpisodeJob) -> str:
        return f"episode {job.episode}"

    def label(self, job: EpisodeJob) -> str:
        return job.task

    def settings(self, replan_every: int) -> dict[str, Any]:
        """``env_preset`` (the one the envs used), ``protocol_env_preset`` (only when it
        differs: ``env_preset`` was set), ``episodes_per_task``, ``max_episode_steps``,
        ``replan_every``."""
        departed = self._used_preset != self.spec.env_preset
        return {
            "env_preset": self._used_preset,
            **({"protocol_env_preset": self.spec.env_preset} if departed else {}),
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
    env_preset: str | None = None,
    **run_options: Any,
) -> dict[str, Any]:
    """Roll the policy on every MetaWorld task and write ``results.json`` (protocol, per-task
    successes with Wilson 95 % intervals and crash reasons, tier means, macro average),
    ``results.md`` (Table 1 layout plus per-task rows) and videos.

    Args:
        checkpoint: a policy checkpoint (see :func:`~dlam.training.load_policy`).
        output_dir: where results go.

    Keyword Args:
        protocol, suite, tasks, episodes_per_task, max_episode_steps, replan_every,
            env_preset: of :class:`MetaWorldBenchmark`.
        **run_options: of :func:`~dlam.eval.policy_benchmark.run_policy_benchmark`
            (``num_videos``, ``num_workers`` (``1``: in this process), ``episode_timeout_s``,
            ``precision``, ``compile_actor``, ``progress``, ``allow_render_mismatch``).

    Returns:
        The results dict written to ``results.json``.

    Raises:
        ValueError: an unknown protocol, suite, env preset or precision; a task whose
            instruction is not in the policy's instruction table.
        RenderMismatchError: the policy's data rendered differently from the evaluation env
            (see :func:`~dlam.eval.policy_benchmark.check_render`).
    """
    benchmark = MetaWorldBenchmark(
        protocol=protocol,
        suite=suite,
        tasks=tasks,
        episodes_per_task=episodes_per_task,
        max_episode_steps=max_episode_steps,
        replan_every=replan_every,
        env_preset=env_preset,
    )
    return run_policy_benchmark(benchmark, checkpoint, output_dir, **run_options)
