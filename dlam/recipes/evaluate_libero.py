"""Evaluate a trained policy on the LIBERO suites: per-task success from the fixed init states,
suite means in the paper's Table 2 layout (Spatial / Object / Goal / Long) and their average.

Run through the evaluation recipe (needs the ``libero`` extra)::

    # the four Table 2 suites, openpi protocol, 3 trials per task (sized for 2 cores)
    MUJOCO_GL=osmesa python -m dlam.recipes.evaluate_policy checkpoint=runs/policy/libero \\
        benchmark=libero
    # the full protocol: 50 trials per task, one per fixed init state, 2 worker processes
    python -m dlam.recipes.evaluate_policy checkpoint=... benchmark=libero trials=full \\
        num_workers=2
    # one suite, the LeRobot protocol, the fast render settings (a departure, recorded)
    python -m dlam.recipes.evaluate_policy checkpoint=... benchmark=libero protocol=lerobot \\
        suites=[libero_object] 'env_overrides={shadows: false, reflections: false}'

Protocol (PROTOCOLS.md, :mod:`dlam.eval.libero_protocol`): trial ``i`` of every task resets
to fixed init state ``i``, sends the preset's dummy action ``[0] * 6 + [-1]`` for its wait
(10 steps, not counted), then runs the policy for at most the suite's step limit, re-planning
every ``replan_every`` executed actions; success is the task's BDDL goal at any step. Trial
``i`` is seeded with the preset's seed plus ``i``.

Trials run in worker processes (:func:`~dlam.eval.worker_pool.run_jobs`): a simulator that
crashes or hangs its worker costs exactly that trial, recorded as a failure with the reason,
and the worker is replaced; ``num_workers=0`` runs them in this process instead (no such
protection). Writes into ``output_dir``: ``results.json`` (protocol, trials, init states, step
limits, per-task successes with Wilson 95 % intervals and crash reasons, suite means, average),
``results.md`` (Table 2 layout plus per-task rows) and ``videos/<suite>_task<t>_trial0.mp4`` of
the first trial of the first ``num_videos`` tasks, taken round-robin over the suites.
"""

from __future__ import annotations

import json
import logging
import math
import os
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from dlam.envs.libero import LIBERO_CAMERAS, LIBERO_PRESETS, LIBERO_SUITES, libero_suite_tasks
from dlam.eval.episode_results import gather_episodes
from dlam.eval.libero_protocol import (
    LIBERO_TABLE_SUITES,
    get_libero_protocol,
    libero_task_key,
    render_libero_table,
    resolve_trials,
    summarize_libero_results,
)
from dlam.eval.libero_rollout import LiberoEpisodeJob, LiberoPolicyWorker, run_libero_episode
from dlam.eval.policy_protocol import TaskResult
from dlam.eval.policy_rollout import PolicyWorker
from dlam.eval.worker_pool import run_jobs
from dlam.modules.flow_actor import FlowActorConfig
from dlam.precision import resolve_precision
from dlam.recipes.evaluate_policy import init_policy_worker, policy_label
from dlam.training.policy import load_policy

__all__ = ["LIBERO_ACTION_DIM", "LIBERO_STATE_DIM", "evaluate_libero_policy", "init_libero_worker"]

logger = logging.getLogger(__name__)

#: What a policy acting in a LIBERO env must produce and may read.
LIBERO_ACTION_DIM = 7
LIBERO_STATE_DIM = 8


def init_libero_worker(
    checkpoint: str,
    replan_every: int,
    num_threads: int,
    precision: str,
    compile_actor: bool,
    make_env: Callable[..., Any] | None,
) -> LiberoPolicyWorker:
    """A worker process's state: the policy of ``checkpoint`` and room for one LIBERO env."""
    policy = init_policy_worker(checkpoint, replan_every, num_threads, precision, compile_actor)
    return LiberoPolicyWorker(policy, make_env=make_env)


def _check_suites(suites: Sequence[str]) -> list[str]:
    suites = list(suites)
    unknown = [s for s in suites if s not in LIBERO_SUITES]
    if unknown or not suites or len(set(suites)) != len(suites):
        raise ValueError(
            f"suites={suites}: expected distinct names from {list(LIBERO_SUITES)} (Table 2: "
            f"{list(LIBERO_TABLE_SUITES)})"
        )
    return suites


def _check_policy(cfg: FlowActorConfig, path: Path) -> None:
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
    num_videos: int = 3,
    num_workers: int = 1,
    episode_timeout_s: float | None = 600.0,
    precision: str = "auto",
    compile_actor: bool = False,
    progress: bool = True,
    make_env: Callable[..., Any] | None = None,
) -> dict[str, Any]:
    """Roll the policy on every task of ``suites`` and write ``results.json``, ``results.md``
    and videos (see the module docstring).

    Args:
        checkpoint: a policy checkpoint (see :func:`~dlam.training.load_policy`)
            whose views are LIBERO cameras, whose actions are 7-dim and whose instruction
            table holds every evaluated task's instruction.
        output_dir: where results go.

    Keyword Args:
        protocol: a :data:`~dlam.eval.libero_protocol.LIBERO_POLICY_PROTOCOLS` name.
        suites: LIBERO suites. Defaults to the four of Table 2.
        trials: ``"reduced"`` (3 per task), ``"full"`` (the protocol's: 50 for openpi) or a
            count; trial ``i`` starts from init state ``i``.
        task_ids: evaluate only these task indices of every suite (``None``: all).
        max_episode_steps: one step limit for every suite (``None``: the protocol's).
        replan_every: executed actions between re-plans (``None``: the protocol's, else the
            policy's own).
        env_overrides: keyword arguments of :func:`~dlam.envs.make_libero_env` replacing the
            preset's (e.g. ``{"shadows": False}``); recorded in the results.
        num_videos: tasks whose first trial is recorded as mp4.
        num_workers: worker processes running trials (``0``: in this process, without
            crash and hang protection).
        episode_timeout_s: wall-clock limit of one trial in a worker (``None``: none).
        precision: of the actor's passes: ``"auto"`` (bf16 autocast where native, else fp32),
            ``"bf16"`` or ``"fp32"`` (:mod:`dlam.precision`).
        compile_actor: compile the actor for inference in every worker.
        progress: show a tqdm bar.
        make_env: the env factory, with the signature of
            :func:`dlam.envs.make_libero_env_from_preset` (the default); a top-level function
            when ``num_workers >= 1``.

    Returns:
        The results dict written to ``results.json``.

    Raises:
        ValueError: an unknown suite, protocol or trial count; a policy whose views, action
            or state size do not fit LIBERO or that lacks a task's instruction.
        ImportError, LiberoSetupError: without the ``libero`` extra or its set-up (the
            message says how to install it).
    """
    suites = _check_suites(suites)
    spec = get_libero_protocol(protocol)
    count = resolve_trials(trials, spec)
    if num_workers < 0:
        raise ValueError(f"num_workers must be >= 0, got {num_workers}")
    overrides = dict(env_overrides or {})
    reserved = {"cameras", "resolution", "max_episode_steps", "init_state_mode", "init_state_id"}
    if reserved & set(overrides):
        raise ValueError(
            f"env_overrides may not set {sorted(reserved & set(overrides))}: the policy fixes the "
            "cameras and resolution, the protocol the step limits and init states"
        )
    preset = LIBERO_PRESETS[spec.env_preset]
    limits = _step_limits(spec.env_preset, suites, max_episode_steps)
    loaded = load_policy(checkpoint)
    cfg = loaded.config
    _check_policy(cfg, loaded.path)
    resolved = resolve_precision(precision, "cpu")  # before any worker starts
    replan = replan_every or spec.replan_every or loaded.replan_every
    if replan > cfg.horizon:
        logger.warning(
            "replan_every=%d exceeds the policy's horizon %d; re-planning every %d",
            replan, cfg.horizon, cfg.horizon,
        )  # fmt: skip
        replan = cfg.horizon
    tasks = _suite_tasks(suites, task_ids, cfg, loaded.path)
    out = Path(output_dir)
    out.mkdir(parents=True, exist_ok=True)
    frozen_overrides = tuple(sorted(overrides.items()))
    jobs = [
        LiberoEpisodeJob(
            suite=suite,
            task_id=task_id,
            trial=trial,
            init_state_id=trial,
            env_preset=spec.env_preset,
            max_steps=limits[suite],
            seed=int(preset["seed"]) + trial,
            record=trial == 0 and rank * len(suites) + s < num_videos,
            env_overrides=frozen_overrides,
        )
        for s, suite in enumerate(suites)
        for rank, task_id in enumerate(tasks[suite])
        for trial in range(count)
    ]
    if num_workers >= 1:
        outcomes = run_jobs(
            jobs,
            init=init_libero_worker,
            init_args=(str(loaded.path), replan, 1, resolved.name, compile_actor, make_env),
            run=run_libero_episode,
            num_workers=num_workers,
            timeout_s=episode_timeout_s,
        )
        worker = None
    else:
        policy = PolicyWorker(
            loaded.actor, cfg, replan, precision=resolved, compile_actor=compile_actor
        )
        worker = LiberoPolicyWorker(policy, make_env=make_env)
        outcomes = ((i, run_libero_episode(worker, job)) for i, job in enumerate(jobs))
    try:
        gathered = gather_episodes(
            jobs,
            outcomes,
            video_dir=out / "videos",
            video_name=lambda job: f"{job.suite}_task{job.task_id}_trial{job.trial}.mp4",
            describe=lambda job: f"trial {job.trial} (init state {job.init_state_id})",
            label=lambda job: libero_task_key(job.suite, job.task_id),
            progress=progress,
        )
    finally:
        if worker is not None:
            worker.close()
    by_task: dict[tuple[str, int], list[int]] = {}
    for index, job in enumerate(jobs):
        by_task.setdefault((job.suite, job.task_id), []).append(index)
    results = {
        suite: [
            TaskResult(
                libero_task_key(suite, task_id),
                [gathered.successes[i] for i in by_task[suite, task_id]],
                [gathered.errors[i] for i in by_task[suite, task_id] if i in gathered.errors],
            )
            for task_id in tasks[suite]
        ]
        for suite in suites
    }
    instructions = {
        libero_task_key(suite, task_id): text
        for suite in suites
        for task_id, text in tasks[suite].items()
    }
    summary = summarize_libero_results(results, instructions=instructions)
    report = {
        "benchmark": "libero",
        "protocol": protocol,
        "env_preset": spec.env_preset,
        "trials": trials,
        "trials_per_task": count,
        "init_states": list(range(count)),
        "max_episode_steps": limits,
        "num_steps_wait": int(preset["num_steps_wait"]),
        "seed": int(preset["seed"]),
        "replan_every": replan,
        "env_overrides": overrides,
        "precision": resolved.describe(),
        "compiled": compile_actor,
        "checkpoint": str(loaded.path),
        "step": loaded.step,
        "encoder": loaded.encoder,
        "videos": gathered.videos,
        **summary,
    }
    (out / "results.json").write_text(json.dumps(report, indent=2, allow_nan=True) + "\n")
    trials_text = (
        f"{count} trials per task (init states 0-{count - 1})"
        if count > 1
        else "1 trial per task (init state 0)"
    )
    note = (
        f"\nProtocol `{protocol}` (env preset `{spec.env_preset}`), {trials_text}, replan every "
        f"{replan}" + (f", env overrides {overrides}" if overrides else "") + ".\n"
    )
    (out / "results.md").write_text(render_libero_table(summary, name=policy_label(loaded)) + note)
    average = summary["average"]
    logger.info("average success %s", "nan" if math.isnan(average) else f"{100 * average:.1f}%")
    return report
