"""Evaluate a trained policy on MetaWorld (per-task success, tier means, their macro average) or,
with ``benchmark=libero``, on the LIBERO suites (:mod:`dlam.recipes.evaluate_libero`).

Examples::

    # MT50 under the ALAM release protocol (10 episodes per task, 200 steps, seed 10)
    MUJOCO_GL=osmesa python -m dlam.recipes.evaluate_policy checkpoint=runs/policy/dlam-seed0
    # MT10, 3 episodes per task, no videos
    python -m dlam.recipes.evaluate_policy checkpoint=runs/policy/dlam-seed0 suite=mt10 \\
        episodes_per_task=3 num_videos=0
    # a few named tasks under the LeRobot protocol
    python -m dlam.recipes.evaluate_policy checkpoint=... tasks=[reach,door-open] protocol=lerobot
    # LIBERO Spatial / Object / Goal / Long (Table 2), openpi protocol, 3 or all 50 trials per task
    python -m dlam.recipes.evaluate_policy checkpoint=... benchmark=libero trials=reduced
    python -m dlam.recipes.evaluate_policy checkpoint=... benchmark=libero trials=full \\
        suites=[libero_spatial,libero_object,libero_goal,libero_10] num_workers=2

Writes into ``output_dir``: ``results.json`` (protocol, checkpoint, per-task successes with Wilson
95 % intervals and crash reasons, tier means, macro average), ``results.md`` (the paper's Table 1
layout plus per-task rows) and ``videos/<task>_ep<e>.mp4`` for the first ``num_videos`` episodes.
An episode whose simulation raises (MuJoCo instability, NaN state, ...) counts as a failure and
its reason is recorded.
"""

from __future__ import annotations

import json
import logging
import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import hydra
import torch
from omegaconf import DictConfig, OmegaConf

from dlam.envs import METAWORLD_PRESETS, metaworld_instruction
from dlam.eval.episode_results import gather_episodes, write_video
from dlam.eval.policy_protocol import (
    SUITES,
    TaskResult,
    get_protocol,
    render_policy_table,
    summarize_policy_results,
)
from dlam.eval.policy_rollout import EpisodeJob, PolicyWorker, run_episode
from dlam.eval.worker_pool import run_jobs
from dlam.precision import resolve_precision
from dlam.recipes import CONFIG_PATH
from dlam.training.policy import LoadedPolicy, load_policy

__all__ = [
    "BENCHMARKS",
    "evaluate_policy",
    "init_policy_worker",
    "main",
    "policy_label",
    "run",
    "write_video",
]

logger = logging.getLogger(__name__)


def init_policy_worker(
    checkpoint: str, replan_every: int, num_threads: int, precision: str, compile_actor: bool
) -> PolicyWorker:
    """A worker process's state: the policy of ``checkpoint`` on ``num_threads`` threads."""
    torch.set_num_threads(num_threads)
    loaded = load_policy(checkpoint)
    return PolicyWorker(
        loaded.actor, loaded.config, replan_every, precision=precision, compile_actor=compile_actor
    )


def policy_label(loaded: LoadedPolicy) -> str:
    """The method name of a results table: ``"flow policy (action-only)"`` or
    ``"flow policy + <encoder variant>"``."""
    variant = (loaded.encoder or {}).get("variant")
    return (
        "flow policy (action-only)"
        if not loaded.config.latent_views
        else f"flow policy + {variant}"
    )


def _tasks(suite: str | None, tasks: Sequence[str] | None) -> list[str]:
    if tasks:
        return list(tasks)
    if suite not in SUITES:
        raise ValueError(f"suite={suite!r}; expected one of {sorted(SUITES)} (or pass tasks=[...])")
    return list(SUITES[suite])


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
    num_videos: int = 3,
    num_workers: int = 1,
    episode_timeout_s: float | None = 600.0,
    precision: str = "auto",
    compile_actor: bool = False,
    progress: bool = True,
) -> dict[str, Any]:
    """Roll the policy on every task and write ``results.json``, ``results.md`` and videos.

    Args:
        checkpoint: a policy checkpoint (see :func:`~dlam.training.load_policy`).
        output_dir: where results go.

    Keyword Args:
        protocol: a :data:`~dlam.eval.policy_protocol.POLICY_PROTOCOLS` name.
        suite: ``"mt50"`` or ``"mt10"`` (ignored when ``tasks`` is given).
        tasks: explicit task names.
        episodes_per_task, max_episode_steps, replan_every: override the protocol's values.
        num_videos: episodes recorded as mp4 (the first ones, over all tasks).
        num_workers: episodes run in this many worker processes (one thread each); ``1``: in
            this process. A worker that crashes or exceeds ``episode_timeout_s`` costs exactly
            its episode, recorded as a failure with the reason; the worker is replaced.
        episode_timeout_s: wall-clock limit of one episode in a worker (``None``: none).
        precision: of the actor's passes: ``"auto"`` (bf16 autocast where native, else fp32),
            ``"bf16"`` or ``"fp32"`` (:mod:`dlam.precision`).
        compile_actor: compile the actor for inference in every worker
            (:meth:`~dlam.modules.FlowMatchingActor.compile_for_inference`; ``python -m
            dlam.bench policy`` measures what it saves).
        progress: show a tqdm bar.

    Returns:
        The results dict written to ``results.json``.

    Raises:
        ValueError: a task's instruction is not in the policy's instruction table.
    """
    spec = get_protocol(protocol)
    env_preset = METAWORLD_PRESETS[spec.env_preset]
    loaded = load_policy(checkpoint)
    resolved = resolve_precision(precision, "cpu")  # logged once, before any worker
    cfg = loaded.config
    episodes = episodes_per_task or spec.episodes_per_task
    max_steps = max_episode_steps or env_preset["max_episode_steps"]
    replan = replan_every or spec.replan_every or loaded.replan_every
    if replan > cfg.horizon:
        logger.warning(
            "replan_every=%d exceeds the policy's horizon %d; re-planning every %d",
            replan,
            cfg.horizon,
            cfg.horizon,
        )
        replan = cfg.horizon
    out = Path(output_dir)
    out.mkdir(parents=True, exist_ok=True)
    task_list = _tasks(suite, tasks)
    unknown = [t for t in task_list if metaworld_instruction(t) not in cfg.instructions]
    if unknown:
        raise ValueError(
            f"the policy at {loaded.path} was not trained on the instructions of tasks {unknown} "
            f"(it knows {len(cfg.instructions)}: {list(cfg.instructions)[:5]}...); evaluate "
            "tasks its dataset covers"
        )
    jobs = [
        EpisodeJob(
            task=task,
            episode=episode,
            seed=env_preset["seed"] + spec.seed_stride * episode,
            env_preset=spec.env_preset,
            max_steps=max_steps,
            record=t * episodes + episode < num_videos,
        )
        for t, task in enumerate(task_list)
        for episode in range(episodes)
    ]
    if num_workers > 1:
        outcomes = run_jobs(
            jobs,
            init=init_policy_worker,
            init_args=(str(loaded.path), replan, 1, resolved.name, compile_actor),
            run=run_episode,
            num_workers=num_workers,
            timeout_s=episode_timeout_s,
        )
    else:
        state = PolicyWorker(
            loaded.actor, cfg, replan, precision=resolved, compile_actor=compile_actor
        )
        outcomes = ((i, run_episode(state, job)) for i, job in enumerate(jobs))
    gathered = gather_episodes(
        jobs,
        outcomes,
        video_dir=out / "videos",
        video_name=lambda job: f"{job.task}_ep{job.episode}.mp4",
        describe=lambda job: f"episode {job.episode}",
        label=lambda job: job.task,
        progress=progress,
    )
    successes, errors = gathered.successes, gathered.errors
    results = []
    for t, task in enumerate(task_list):
        indices = range(t * episodes, (t + 1) * episodes)
        results.append(
            TaskResult(
                task, [successes[i] for i in indices], [errors[i] for i in indices if i in errors]
            )
        )
    summary = summarize_policy_results(results)
    report = {
        "benchmark": "metaworld",
        "protocol": protocol,
        "env_preset": spec.env_preset,
        "episodes_per_task": episodes,
        "max_episode_steps": max_steps,
        "replan_every": replan,
        "precision": resolved.describe(),
        "compiled": compile_actor,
        "checkpoint": str(loaded.path),
        "step": loaded.step,
        "encoder": loaded.encoder,
        "videos": gathered.videos,
        **summary,
    }
    (out / "results.json").write_text(json.dumps(report, indent=2, allow_nan=True) + "\n")
    (out / "results.md").write_text(render_policy_table(summary, name=policy_label(loaded)))
    average = summary["average"]
    logger.info("average success %s", "nan" if math.isnan(average) else f"{100 * average:.1f}%")
    return report


def _run_options(config: dict[str, Any]) -> dict[str, Any]:
    """How episodes run (workers, timeout, precision, compile, videos, progress): the keyword
    arguments both benchmarks' evaluations take from the config."""
    return {
        "num_videos": config["num_videos"],
        "num_workers": config["num_workers"],
        "episode_timeout_s": config["episode_timeout_s"],
        "precision": config["precision"],
        "compile_actor": config["compile"],
        "progress": config["progress"],
    }


def _evaluate_metaworld(config: dict[str, Any]) -> dict[str, Any]:
    return evaluate_policy(
        config["checkpoint"],
        config["output_dir"],
        protocol=config["protocol"],
        suite=config["suite"],
        tasks=config["tasks"],
        episodes_per_task=config["episodes_per_task"],
        max_episode_steps=config["max_episode_steps"],
        replan_every=config["replan_every"],
        **_run_options(config),
    )


def _evaluate_libero(config: dict[str, Any]) -> dict[str, Any]:
    from dlam.recipes.evaluate_libero import evaluate_libero_policy

    return evaluate_libero_policy(
        config["checkpoint"],
        config["output_dir"],
        protocol=config["protocol"],
        suites=config["suites"],
        trials=config["trials"],
        task_ids=config["task_ids"],
        max_episode_steps=config["max_episode_steps"],
        replan_every=config["replan_every"],
        env_overrides=config["env_overrides"],
        **_run_options(config),
    )


#: ``benchmark`` (the config group ``configs/benchmark``) -> its evaluation ``(config) -> report``.
BENCHMARKS = {"metaworld": _evaluate_metaworld, "libero": _evaluate_libero}


def run(config: dict[str, Any]) -> dict[str, Any]:
    """Evaluates as the composed ``evaluate_policy`` config (a plain dict) says.

    Raises:
        ValueError: on an unknown ``benchmark`` (the message lists the valid ones).
    """
    benchmark = config.get("benchmark", "metaworld")
    if benchmark not in BENCHMARKS:
        raise ValueError(f"benchmark={benchmark!r}; expected one of {sorted(BENCHMARKS)}")
    if config["num_threads"]:
        torch.set_num_threads(config["num_threads"])
    return BENCHMARKS[benchmark](config)


@hydra.main(config_path=CONFIG_PATH, config_name="evaluate_policy", version_base=None)
def main(cfg: DictConfig) -> None:
    """Entry point of ``python -m dlam.recipes.evaluate_policy``."""
    config = OmegaConf.to_container(cfg, resolve=True)
    report = run(config)
    print(f"average success: {report['average']:.4f} ({config['output_dir']}/results.md)")


if __name__ == "__main__":
    main()
