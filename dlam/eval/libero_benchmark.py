"""The LIBERO policy benchmark: per-task success from the fixed init states, suite means in the
paper's Table 2 layout (Spatial / Object / Goal / Long) and their average (needs the ``libero``
extra).

Protocol (PROTOCOLS.md, :mod:`dlam.eval.libero_protocol`): trial ``i`` of every task resets to
fixed init state ``i``, sends the preset's dummy action ``[0] * 6 + [-1]`` for its wait (10
steps, not counted), then runs the policy for at most the suite's step limit, re-planning every
``replan_every`` executed actions; success is the task's BDDL goal at any step. Trial ``i`` is
seeded with the preset's seed plus ``i``.

Trials run in worker processes (``num_workers >= 1``, :func:`~dlam.eval.worker_pool.run_jobs`):
a simulator that crashes or hangs its worker costs exactly that trial, recorded as a failure
with the reason, and the worker is replaced; ``num_workers=0`` runs them in this process (no
such protection). ``results.json`` adds the trials, init states, step limits, the wait, the seed
and the env overrides; ``results.md`` notes the protocol under the table; the first trial of the
first ``num_videos`` tasks, taken round-robin over the suites, is recorded as
``videos/<suite>_task<t>_trial0.mp4``.
"""

from __future__ import annotations

import os
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from dlam.envs.libero import (
    LIBERO_CAMERAS,
    LIBERO_PRESETS,
    LIBERO_SUITES,
    libero_render_description,
    libero_suite_tasks,
)
from dlam.eval.libero_protocol import (
    LIBERO_TABLE_SUITES,
    get_libero_protocol,
    libero_task_key,
    render_libero_table,
    resolve_trials,
    summarize_libero_results,
)
from dlam.eval.libero_rollout import (
    EnvFactory,
    LiberoEpisodeJob,
    LiberoPolicyWorker,
    init_libero_worker,
    run_libero_episode,
)
from dlam.eval.policy_benchmark import EpisodePlan, PolicyBenchmark, run_policy_benchmark
from dlam.eval.policy_protocol import TaskResult
from dlam.eval.policy_rollout import PolicyWorker
from dlam.modules.flow_actor import FlowActorConfig
from dlam.training.policy import LoadedPolicy

__all__ = [
    "LIBERO_ACTION_DIM",
    "LIBERO_STATE_DIM",
    "LiberoBenchmark",
    "evaluate_libero_policy",
]

#: What a policy acting in a LIBERO env must produce and may read.
LIBERO_ACTION_DIM = 7
LIBERO_STATE_DIM = 8
#: ``make_libero_env`` arguments the policy (cameras, resolution) or the protocol (step limits,
#: init states) fixes: ``env_overrides`` may not set them.
_RESERVED_ENV_ARGS = frozenset(
    {"cameras", "resolution", "max_episode_steps", "init_state_mode", "init_state_id"}
)


def _check_suites(suites: Sequence[str]) -> list[str]:
    suites = list(suites)
    unknown = [s for s in suites if s not in LIBERO_SUITES]
    if unknown or not suites or len(set(suites)) != len(suites):
        raise ValueError(
            f"suites={suites}: expected distinct names from {list(LIBERO_SUITES)} (Table 2: "
            f"{list(LIBERO_TABLE_SUITES)})"
        )
    return suites


def _check_policy_config(cfg: FlowActorConfig, path: Path) -> None:
    """The policy must read LIBERO's cameras and state and write its 7-dim actions."""
    unknown = [v for v in cfg.views if v not in LIBERO_CAMERAS]
    if unknown:
        raise ValueError(
            f"the policy at {path} reads views {list(cfg.views)}; LIBERO renders "
            f"{list(LIBERO_CAMERAS)} (views {unknown} do not exist there): evaluate a policy "
            "trained on LIBERO cameras"
        )
    if cfg.action_dim != LIBERO_ACTION_DIM:
        raise ValueError(
            f"the policy at {path} writes {cfg.action_dim}-dim actions; LIBERO takes "
            f"{LIBERO_ACTION_DIM} (end-effector delta pose + gripper)"
        )
    if cfg.state_dim not in (None, LIBERO_STATE_DIM):
        raise ValueError(
            f"the policy at {path} reads a {cfg.state_dim}-dim state; LIBERO's is "
            f"{LIBERO_STATE_DIM}-dim (eef position, axis-angle, gripper fingers)"
        )


def _suite_tasks(
    suites: Sequence[str], task_ids: Sequence[int] | None, cfg: FlowActorConfig, path: Path
) -> dict[str, dict[int, str]]:
    """``{suite: {task_id: instruction}}``; every instruction must be one the policy knows."""
    tasks: dict[str, dict[int, str]] = {}
    unknown = []
    known = set(cfg.instructions)
    for suite in suites:
        instructions = libero_suite_tasks(suite)  # raises with the install hint without the extra
        ids = range(len(instructions)) if task_ids is None else list(task_ids)
        bad = [t for t in ids if not 0 <= t < len(instructions)]
        if bad:
            raise ValueError(f"task_ids {bad} are not in [0, {len(instructions)}) for {suite!r}")
        tasks[suite] = {t: instructions[t] for t in ids}
        unknown += [
            f"{libero_task_key(suite, t)} {text!r}"
            for t, text in tasks[suite].items()
            if text not in known
        ]
    if unknown:
        shown = "; ".join(unknown[:5]) + ("; ..." if len(unknown) > 5 else "")
        raise ValueError(
            f"the policy at {path} was not trained on the instructions of {len(unknown)} "
            f"LIBERO tasks ({shown}); it knows {len(cfg.instructions)}: "
            f"{list(cfg.instructions)[:3]}...; evaluate suites its dataset covers (suites=[...])"
        )
    return tasks


def _step_limits(
    preset: str, suites: Sequence[str], max_episode_steps: int | None
) -> dict[str, int]:
    """Suite -> its step limit: ``max_episode_steps`` for all, else the preset's."""
    if max_episode_steps is not None:
        return dict.fromkeys(suites, int(max_episode_steps))
    limits = LIBERO_PRESETS[preset]["max_episode_steps"]
    missing = [s for s in suites if s not in limits]
    if missing:
        raise ValueError(
            f"the {preset!r} protocol gives no step limit for {missing} (it has {sorted(limits)}); "
            "pass max_episode_steps"
        )
    return {s: int(limits[s]) for s in suites}


class LiberoBenchmark(PolicyBenchmark):
    """LIBERO suites under a :data:`~dlam.eval.libero_protocol.LIBERO_POLICY_PROTOCOLS` protocol.

    Keyword Args:
        protocol: the protocol name.
        suites: LIBERO suites.
        trials: ``"reduced"`` (3 per task), ``"full"`` (the protocol's: 50 for openpi) or a
            count; trial ``i`` starts from init state ``i``.
        task_ids: evaluate only these task indices of every suite (``None``: all).
        max_episode_steps: one step limit for every suite (``None``: the protocol's).
        replan_every: executed actions between re-plans (``None``: the protocol's, else the
            policy's own).
        env_overrides: keyword arguments of :func:`~dlam.envs.make_libero_env` replacing the
            preset's (e.g. ``{"shadows": False}``); recorded in the results.
        make_env: the env factory, with the signature of
            :func:`dlam.envs.make_libero_env_from_preset` (the default); a top-level function
            when trials run in worker processes.

    Raises:
        ValueError: an unknown suite, protocol or trial count; ``env_overrides`` setting what
            the policy or the protocol fixes; a suite without a step limit.
    """

    name = "libero"
    config_keys = (
        "protocol",
        "suites",
        "trials",
        "task_ids",
        "max_episode_steps",
        "replan_every",
        "env_overrides",
    )
    min_worker_processes = 1
    render_remedy = (
        "Collect the data under the protocol's env preset (python -m dlam.recipes.collect "
        "data=libero data.env_preset={preset} data.render_size=<its render size>) and retrain, "
        "or set the render switches the data used (env_overrides={shadows: ..., reflections: "
        "..., render_size: ...})."
    )
    init_worker = staticmethod(init_libero_worker)
    run_episode = staticmethod(run_libero_episode)

    def __init__(
        self,
        *,
        protocol: str,
        suites: Sequence[str],
        trials: str | int,
        task_ids: Sequence[int] | None,
        max_episode_steps: int | None,
        replan_every: int | None,
        env_overrides: Mapping[str, Any] | None,
        make_env: EnvFactory | None = None,
    ) -> None:
        self.suites = _check_suites(suites)
        self.protocol = protocol
        self.spec = get_libero_protocol(protocol)
        self.trials = trials
        self.count = resolve_trials(trials, self.spec)
        self.overrides = dict(env_overrides or {})
        reserved = sorted(_RESERVED_ENV_ARGS & set(self.overrides))
        if reserved:
            raise ValueError(
                f"env_overrides may not set {reserved}: the policy fixes the cameras and "
                "resolution, the protocol the step limits and init states"
            )
        self.preset = LIBERO_PRESETS[self.spec.env_preset]
        self.limits = _step_limits(self.spec.env_preset, self.suites, max_episode_steps)
        self.task_ids = task_ids
        self.replan_every = replan_every or self.spec.replan_every
        self.make_env = make_env

    def check_policy(self, policy: LoadedPolicy) -> None:
        """Its views must be LIBERO cameras, its actions 7-dim, its state (if any) 8-dim."""
        _check_policy_config(policy.config, policy.path)

    def plan(self, policy: LoadedPolicy, *, num_videos: int) -> EpisodePlan:
        """``trials`` trials per task of every suite; the first trial of the first
        ``num_videos`` tasks, round-robin over the suites, is recorded.

        Raises:
            ImportError, LiberoSetupError: without the ``libero`` extra or its set-up.
        """
        tasks = _suite_tasks(self.suites, self.task_ids, policy.config, policy.path)
        overrides = tuple(sorted(self.overrides.items()))
        jobs = [
            LiberoEpisodeJob(
                suite=suite,
                task_id=task_id,
                trial=trial,
                init_state_id=trial,
                env_preset=self.spec.env_preset,
                max_steps=self.limits[suite],
                seed=int(self.preset["seed"]) + trial,
                record=trial == 0 and rank * len(self.suites) + s < num_videos,
                env_overrides=overrides,
            )
            for s, suite in enumerate(self.suites)
            for rank, task_id in enumerate(tasks[suite])
            for trial in range(self.count)
        ]
        by_task: dict[str, list[int]] = {}
        for index, job in enumerate(jobs):
            by_task.setdefault(libero_task_key(job.suite, job.task_id), []).append(index)
        instructions = {
            libero_task_key(suite, task_id): text
            for suite in self.suites
            for task_id, text in tasks[suite].items()
        }
        return EpisodePlan(jobs, [(key, by_task[key]) for key in instructions], instructions)

    def render_description(self, policy: LoadedPolicy) -> dict[str, Any]:
        """:func:`~dlam.envs.libero.libero_render_description` of the preset's settings with
        :attr:`overrides`, for the policy's views and frame size (camera poses, fixed by each
        task's scene, are not described, so not compared)."""
        settings = {**self.preset, **self.overrides}
        return libero_render_description(
            policy.config.views,
            resolution=policy.config.image_size,
            render_size=settings.get("render_size"),
            shadows=settings.get("shadows", False),
            reflections=settings.get("reflections", False),
            preset=self.spec.env_preset,
        )

    @property
    def worker_args(self) -> tuple[Any, ...]:
        return (self.make_env,)

    @contextmanager
    def local_worker(self, policy: PolicyWorker) -> Iterator[LiberoPolicyWorker]:
        worker = LiberoPolicyWorker(policy, make_env=self.make_env)
        try:
            yield worker
        finally:
            worker.close()

    def video_name(self, job: LiberoEpisodeJob) -> str:
        return f"{job.suite}_task{job.task_id}_trial{job.trial}.mp4"

    def describe(self, job: LiberoEpisodeJob) -> str:
        return f"trial {job.trial} (init state {job.init_state_id})"

    def label(self, job: LiberoEpisodeJob) -> str:
        return libero_task_key(job.suite, job.task_id)

    def settings(self, replan_every: int) -> dict[str, Any]:
        return {
            "env_preset": self.spec.env_preset,
            "trials": self.trials,
            "trials_per_task": self.count,
            "init_states": list(range(self.count)),
            "max_episode_steps": self.limits,
            "num_steps_wait": int(self.preset["num_steps_wait"]),
            "seed": int(self.preset["seed"]),
            "replan_every": replan_every,
            "env_overrides": self.overrides,
        }

    def summarize(self, results: Sequence[TaskResult], plan: EpisodePlan) -> dict[str, Any]:
        """:func:`~dlam.eval.libero_protocol.summarize_libero_results` (suite means, average)."""
        suite_of = {libero_task_key(job.suite, job.task_id): job.suite for job in plan.jobs}
        by_suite: dict[str, list[TaskResult]] = {suite: [] for suite in self.suites}
        for result in results:
            by_suite[suite_of[result.task]].append(result)
        return summarize_libero_results(by_suite, instructions=plan.instructions)

    def render(self, summary: Mapping[str, Any], *, name: str, replan_every: int) -> str:
        """The Table 2 layout, then a line naming the protocol, trials and overrides."""
        count = self.count
        trials_text = (
            f"{count} trials per task (init states 0-{count - 1})"
            if count > 1
            else "1 trial per task (init state 0)"
        )
        note = (
            f"\nProtocol `{self.protocol}` (env preset `{self.spec.env_preset}`), {trials_text}, "
            f"replan every {replan_every}"
            + (f", env overrides {self.overrides}" if self.overrides else "")
            + ".\n"
        )
        return render_libero_table(summary, name=name) + note


def evaluate_libero_policy(
    checkpoint: str | os.PathLike,
    output_dir: str | os.PathLike,
    *,
    protocol: str = "openpi",
    suites: Sequence[str] = LIBERO_TABLE_SUITES,
    trials: str | int = "reduced",
    task_ids: Sequence[int] | None = None,
    max_episode_steps: int | None = None,
    replan_every: int | None = None,
    env_overrides: Mapping[str, Any] | None = None,
    make_env: EnvFactory | None = None,
    **run_options: Any,
) -> dict[str, Any]:
    """Roll the policy on every task of ``suites`` and write ``results.json`` (protocol, trials,
    init states, step limits, per-task successes with Wilson 95 % intervals and crash reasons,
    suite means, average), ``results.md`` (Table 2 layout plus per-task rows) and videos (see
    the module docstring).

    Args:
        checkpoint: a policy checkpoint (see :func:`~dlam.training.load_policy`) whose views
            are LIBERO cameras, whose actions are 7-dim and whose instruction table holds every
            evaluated task's instruction.
        output_dir: where results go.

    Keyword Args:
        protocol, suites, trials, task_ids, max_episode_steps, replan_every, env_overrides,
            make_env: of :class:`LiberoBenchmark`; ``suites`` defaults to the four of Table 2.
        **run_options: of :func:`~dlam.eval.policy_benchmark.run_policy_benchmark`
            (``num_videos``: tasks whose first trial is recorded; ``num_workers`` (``0``: in
            this process); ``episode_timeout_s``, ``precision``, ``compile_actor``,
            ``progress``).

    Returns:
        The results dict written to ``results.json``.

    Raises:
        ValueError: an unknown suite, protocol or trial count; a policy whose views, action
            or state size do not fit LIBERO or that lacks a task's instruction.
        ImportError, LiberoSetupError: without the ``libero`` extra or its set-up (the
            message says how to install it).
    """
    benchmark = LiberoBenchmark(
        protocol=protocol,
        suites=suites,
        trials=trials,
        task_ids=task_ids,
        max_episode_steps=max_episode_steps,
        replan_every=replan_every,
        env_overrides=env_overrides,
        make_env=make_env,
    )
    return run_policy_benchmark(benchmark, checkpoint, output_dir, **run_options)
