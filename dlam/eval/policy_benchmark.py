"""The skeleton every policy benchmark shares: load the policy, resolve precision and re-planning,
run the benchmark's episodes (in this process or in worker processes), gather them per task,
summarize and write ``results.json`` and ``results.md``.

Before any episode runs, the env the benchmark would build is described
(:meth:`PolicyBenchmark.render_description`, the same describe functions collection writes
``metadata["render"]`` with) and compared with the render description the checkpoint carries
(its training data's): a difference in any camera's pose, fovy, flip, resolution or any render
switch raises :class:`RenderMismatchError` listing each field, unless
``allow_render_mismatch=True`` (a warning; the differences go into ``results.json["render"]``).

A benchmark (:class:`PolicyBenchmark`: :class:`~dlam.eval.metaworld_benchmark.MetaWorldBenchmark`,
:class:`~dlam.eval.libero_benchmark.LiberoBenchmark`) supplies only what differs: which policies it
accepts, its episode jobs and how they group into tasks, its worker functions, and its summary and
table. :func:`run_policy_benchmark` runs one.
"""

from __future__ import annotations

import json
import logging
import math
import os
from abc import ABC, abstractmethod
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import ExitStack, contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar

from dlam.data.format import render_differences
from dlam.eval.episode_results import gather_episodes
from dlam.eval.policy_protocol import TaskResult
from dlam.eval.policy_rollout import EpisodeOutcome, PolicyWorker
from dlam.eval.worker_pool import run_jobs
from dlam.precision import resolve_precision
from dlam.training.policy import LoadedPolicy, load_policy

__all__ = [
    "RENDER_OVERRIDE",
    "EpisodePlan",
    "PolicyBenchmark",
    "RenderMismatchError",
    "check_render",
    "policy_label",
    "run_policy_benchmark",
]

logger = logging.getLogger(__name__)

#: The override a render refusal names (the recipe's option).
RENDER_OVERRIDE = "allow_render_mismatch=true"


class RenderMismatchError(ValueError):
    """The evaluation env renders differently from the policy's training data (or the policy's
    data record no render description); the message lists each differing field and the ways
    on."""


def check_render(
    trained: Mapping[str, Any] | None,
    evaluated: Mapping[str, Any],
    *,
    cameras: Sequence[str],
    allow: bool,
    checkpoint: str | os.PathLike,
    remedy: str = "",
) -> dict[str, Any]:
    """Compares the checkpoint's render description with the evaluation env's.

    Args:
        trained: the checkpoint's (:attr:`~dlam.training.LoadedPolicy.render`; ``None``:
            a legacy checkpoint or data without one).
        evaluated: the evaluation env's.

    Keyword Args:
        cameras: the cameras the policy reads (only these are compared).
        allow: log a warning instead of raising.
        checkpoint: named in the messages.
        remedy: the benchmark's advice, added to the refusal (how to match the two);
            ``{preset}`` is replaced by the evaluation's preset.

    Returns:
        ``results.json["render"]``: ``{"evaluated", "trained", "mismatches": [str],
        "mismatch_allowed": bool}``.

    Raises:
        RenderMismatchError: on a difference or a missing description, unless ``allow``.
    """
    if trained is None:
        mismatches = [
            "render: the checkpoint records no render description (its data were collected "
            "before collection recorded metadata['render'], or imported)"
        ]
        problem = (
            f"the policy at {checkpoint} carries no render description of its training data, "
            "so it cannot be checked that the evaluation renders its cameras the same way. "
            "Re-collect the data (python -m dlam.recipes.collect records it) and retrain"
        )
    else:
        mismatches = render_differences(trained, evaluated, cameras)
        problem = (
            f"the policy at {checkpoint} was trained on frames rendered differently from the "
            f"evaluation env ({evaluated.get('simulator')} preset {evaluated.get('preset')!r}, "
            f"data preset {trained.get('preset')!r}): " + "; ".join(mismatches)
        )
    if mismatches:
        if not allow:
            # the benchmark's remedy matches two descriptions; a missing one needs new data
            hint = (
                " " + remedy.format(preset=evaluated.get("preset"))
                if remedy and trained is not None
                else ""
            )
            raise RenderMismatchError(
                f"{problem}.{hint} Or pass {RENDER_OVERRIDE} to evaluate anyway (the differences "
                "are recorded in results.json)."
            )
        logger.warning("%s; evaluating anyway (%s).", problem, RENDER_OVERRIDE)
    return {
        "evaluated": dict(evaluated),
        "trained": None if trained is None else dict(trained),
        "mismatches": mismatches,
        "mismatch_allowed": bool(allow and mismatches),
    }


def policy_label(loaded: LoadedPolicy) -> str:
    """The method name of a results table: ``"flow policy (action-only)"`` or
    ``"flow policy + <encoder variant>"``."""
    variant = (loaded.encoder or {}).get("variant")
    return (
        "flow policy (action-only)"
        if not loaded.config.latent_views
        else f"flow policy + {variant}"
    )


@dataclass(frozen=True)
class EpisodePlan:
    """What one evaluation runs.

    Attributes:
        jobs: the benchmark's picklable episode jobs, in run order.
        tasks: ``(task key, indices of its jobs)`` per task, in table order.
        instructions: task key -> its language instruction.
    """

    jobs: list[Any]
    tasks: list[tuple[str, list[int]]]
    instructions: dict[str, str] = field(default_factory=dict)


class PolicyBenchmark(ABC):
    """What one benchmark's policy evaluation adds to the shared skeleton.

    A subclass validates its settings in ``__init__`` (before any policy is loaded), builds
    itself from the recipe config with :meth:`from_config` and sets the class attributes below.

    Attributes:
        name: the registry name, written as ``results.json["benchmark"]``.
        config_keys: the recipe-config keys (``configs/benchmark/<name>.yaml``) that are its
            ``__init__`` keyword arguments.
        min_worker_processes: a ``num_workers`` at least this runs episodes in worker processes
            (:func:`~dlam.eval.worker_pool.run_jobs`); a smaller one runs them in this process.
        init_worker: a top-level ``(checkpoint, replan_every, num_threads, precision,
            compile_actor, *worker_args) -> state`` building a worker process's state.
        run_episode: a top-level ``(state, job) -> EpisodeOutcome``.
        protocol: the protocol name, written as ``results.json["protocol"]``.
        replan_every: executed actions between re-plans (``None``: the policy's own).
        render_remedy: how to make data and evaluation render alike, quoted by a render
            refusal (``{preset}``: the evaluation env's preset).
    """

    name: ClassVar[str]
    config_keys: ClassVar[tuple[str, ...]]
    min_worker_processes: ClassVar[int]
    init_worker: ClassVar[Callable[..., Any]]
    run_episode: ClassVar[Callable[[Any, Any], EpisodeOutcome]]
    protocol: str
    replan_every: int | None
    render_remedy: ClassVar[str] = ""

    @classmethod
    def from_config(cls, config: Mapping[str, Any]) -> PolicyBenchmark:
        """The benchmark the composed ``evaluate_policy`` config describes (its
        :attr:`config_keys`)."""
        return cls(**{key: config[key] for key in cls.config_keys})

    def check_policy(self, policy: LoadedPolicy) -> None:  # noqa: B027 (optional hook)
        """Raises ``ValueError`` for a policy that cannot act in this benchmark."""

    @abstractmethod
    def plan(self, policy: LoadedPolicy, *, num_videos: int) -> EpisodePlan:
        """The episodes to run, the first ``num_videos`` recorded.

        Raises:
            ValueError: the policy lacks the instruction of a task to evaluate.
        """

    @abstractmethod
    def render_description(self, policy: LoadedPolicy) -> dict[str, Any]:
        """The render description (:mod:`dlam.data.format`) of the env the episodes of
        :meth:`plan` run in, for ``policy``'s views and frame size (called after :meth:`plan`)."""

    @property
    def worker_args(self) -> tuple[Any, ...]:
        """Extra arguments of :attr:`init_worker` after the policy's five."""
        return ()

    @contextmanager
    def local_worker(self, policy: PolicyWorker) -> Iterator[Any]:
        """The state :attr:`run_episode` takes when episodes run in this process."""
        yield policy

    @abstractmethod
    def video_name(self, job: Any) -> str:
        """The file name of ``job``'s video."""

    @abstractmethod
    def describe(self, job: Any) -> str:
        """The prefix of ``job``'s error (e.g. ``"episode 3"``)."""

    @abstractmethod
    def label(self, job: Any) -> str:
        """``job``'s task in logs and the progress bar."""

    @abstractmethod
    def settings(self, replan_every: int) -> dict[str, Any]:
        """The evaluation settings written to ``results.json`` after ``benchmark`` and
        ``protocol``."""

    @abstractmethod
    def summarize(self, results: Sequence[TaskResult], plan: EpisodePlan) -> dict[str, Any]:
        """The summary (per-task entries, group means, ``"average"``) from one
        :class:`~dlam.eval.policy_protocol.TaskResult` per planned task."""

    @abstractmethod
    def render(self, summary: Mapping[str, Any], *, name: str, replan_every: int) -> str:
        """The markdown of ``results.md``; ``name`` is the method cell."""


def run_policy_benchmark(
    benchmark: PolicyBenchmark,
    checkpoint: str | os.PathLike,
    output_dir: str | os.PathLike,
    *,
    num_videos: int = 3,
    num_workers: int = 1,
    episode_timeout_s: float | None = 600.0,
    precision: str = "auto",
    compile_actor: bool = False,
    progress: bool = True,
    allow_render_mismatch: bool = False,
) -> dict[str, Any]:
    """Roll the policy of ``checkpoint`` on ``benchmark`` and write ``results.json``,
    ``results.md`` and ``videos/`` into ``output_dir``.

    Re-planning is ``benchmark.replan_every``, else the policy's own, capped at its horizon.
    An episode that crashes, or whose worker process crashes or hangs, is a failure with its
    reason (a replaced worker costs exactly its episode).

    Args:
        benchmark: what to evaluate.
        checkpoint: a policy checkpoint (see :func:`~dlam.training.load_policy`).
        output_dir: where results go.

    Keyword Args:
        num_videos: episodes recorded as mp4 (which ones is the benchmark's choice).
        num_workers: worker processes running episodes, one thread each; below
            ``benchmark.min_worker_processes`` (MetaWorld: 2, LIBERO: 1) episodes run in this
            process, without crash and hang protection.
        episode_timeout_s: wall-clock limit of one episode in a worker (``None``: none).
        precision: of the actor's passes: ``"auto"`` (bf16 autocast where native, else fp32),
            ``"bf16"`` or ``"fp32"`` (:mod:`dlam.precision`).
        compile_actor: compile the actor for inference in every worker
            (:meth:`~dlam.modules.FlowMatchingActor.compile_for_inference`; ``python -m
            dlam.bench policy`` measures what it saves).
        progress: show a tqdm bar.
        allow_render_mismatch: evaluate a policy whose training data rendered differently
            from the evaluation env (or recorded no render description), with a warning.

    Returns:
        The results dict written to ``results.json``: ``benchmark``, ``protocol``, the
        benchmark's :meth:`~PolicyBenchmark.settings`, ``precision``, ``compiled``,
        ``checkpoint``, ``step``, ``encoder``, ``data`` (the training dataset's path and digest,
        or ``None``), ``render`` (:func:`check_render`), ``videos``
        and the benchmark's summary.

    Raises:
        ValueError: a negative ``num_workers``, an unknown ``precision``, or a policy the
            benchmark refuses.
        RenderMismatchError: the policy's training data rendered differently from the
            evaluation env, or record no render description (unless ``allow_render_mismatch``).
    """
    if num_workers < 0:
        raise ValueError(f"num_workers must be >= 0, got {num_workers}")
    loaded = load_policy(checkpoint)
    benchmark.check_policy(loaded)
    resolved = resolve_precision(precision, "cpu")  # logged once, before any worker
    horizon = loaded.config.horizon
    replan = benchmark.replan_every or loaded.replan_every
    if replan > horizon:
        logger.warning(
            "replan_every=%d exceeds the policy's horizon %d; re-planning every %d",
            replan, horizon, horizon,
        )  # fmt: skip
        replan = horizon
    plan = benchmark.plan(loaded, num_videos=num_videos)
    render = check_render(
        loaded.render,
        benchmark.render_description(loaded),
        cameras=loaded.config.views,
        allow=allow_render_mismatch,
        checkpoint=loaded.path,
        remedy=benchmark.render_remedy,
    )
    out = Path(output_dir)
    out.mkdir(parents=True, exist_ok=True)
    with ExitStack() as stack:
        if num_workers >= benchmark.min_worker_processes:
            outcomes = run_jobs(
                plan.jobs,
                init=benchmark.init_worker,
                init_args=(str(loaded.path), replan, 1, resolved.name, compile_actor)
                + benchmark.worker_args,
                run=benchmark.run_episode,
                num_workers=num_workers,
                timeout_s=episode_timeout_s,
            )
        else:
            policy = PolicyWorker(
                loaded.actor, loaded.config, replan, precision=resolved, compile_actor=compile_actor
            )
            state = stack.enter_context(benchmark.local_worker(policy))
            outcomes = ((i, benchmark.run_episode(state, job)) for i, job in enumerate(plan.jobs))
        gathered = gather_episodes(
            plan.jobs,
            outcomes,
            video_dir=out / "videos",
            video_name=benchmark.video_name,
            describe=benchmark.describe,
            label=benchmark.label,
            progress=progress,
        )
    results = [
        TaskResult(
            key,
            [gathered.successes[i] for i in indices],
            [gathered.errors[i] for i in indices if i in gathered.errors],
        )
        for key, indices in plan.tasks
    ]
    summary = benchmark.summarize(results, plan)
    report = {
        "benchmark": benchmark.name,
        "protocol": benchmark.protocol,
        **benchmark.settings(replan),
        "precision": resolved.describe(),
        "compiled": compile_actor,
        "checkpoint": str(loaded.path),
        "step": loaded.step,
        "encoder": loaded.encoder,
        "data": loaded.data,
        "render": render,
        "videos": gathered.videos,
        **summary,
    }
    (out / "results.json").write_text(json.dumps(report, indent=2, allow_nan=True) + "\n")
    table = benchmark.render(summary, name=policy_label(loaded), replan_every=replan)
    (out / "results.md").write_text(table)
    average = summary["average"]
    logger.info("average success %s", "nan" if math.isnan(average) else f"{100 * average:.1f}%")
    return report
