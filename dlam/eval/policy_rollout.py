"""One MetaWorld evaluation episode of a flow-matching policy, runnable in a worker process.

:func:`run_episode` is what :func:`dlam.eval.worker_pool.run_jobs` calls per job: it builds the
task's env from a protocol preset, rolls the policy (only actions are executed, through the chunk
queue) and returns whether it succeeded. A simulation that raises (MuJoCo instability, NaN state,
...) is a failure with its reason, never an exception.

Everything an episode draws follows from its identity: the env from the job's seed, the flow's
noise (the initial noise of every chunk's ODE) from :func:`episode_noise_seed` of the seed, task
and episode index, drawn inside :func:`seeded_torch` (torch's CPU RNG seeded for the episode and
restored after it). An episode's actions are then the same in this process or in any worker
process, whatever ran before it.
"""

from __future__ import annotations

import logging
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass

import torch
from torchrl.envs import InitTracker

from dlam.data import episode_seed
from dlam.envs import make_metaworld_env_from_preset
from dlam.keys import ACTION_KEY, SUCCESS_KEY, image_key
from dlam.modules.flow_actor import FlowActorConfig, FlowMatchingActor, chunk_executor
from dlam.precision import Precision, resolve_precision
from dlam.training.policy import load_policy

__all__ = [
    "EpisodeJob",
    "EpisodeOutcome",
    "PolicyWorker",
    "episode_noise_seed",
    "init_policy_worker",
    "run_episode",
    "seeded_torch",
]

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class EpisodeJob:
    """One episode: the task, its index and env seed, the env preset, the step limit, and
    whether to return its frames (for a video)."""

    task: str
    episode: int
    seed: int
    env_preset: str
    max_steps: int
    record: bool = False


@dataclass(frozen=True)
class EpisodeOutcome:
    """What one episode gave.

    Attributes:
        success: the task succeeded at some step (a crashed episode did not).
        error: why the episode crashed (``None`` if it did not).
        frames: uint8 ``[T, 3, H, W]`` of the first view when the job asked for them.
        actions: the executed actions float32 ``[T, A]`` (``None`` for a crashed episode): with
            the episode's seeds (:func:`episode_noise_seed`) they are the same in any worker
            and any order.
    """

    success: bool
    error: str | None
    frames: torch.Tensor | None
    actions: torch.Tensor | None = None


def episode_noise_seed(seed: int, task: str, episode: int) -> int:
    """The seed of the flow's noise in episode ``episode`` of ``task`` under the env seed
    ``seed``: a fixed function of the three (:func:`dlam.data.episode_seed`'s), so two
    episodes of a task, or the same episode of two tasks, draw different noise."""
    return episode_seed(seed, task, episode)


@contextmanager
def seeded_torch(seed: int) -> Iterator[None]:
    """Inside, torch's CPU RNG is seeded with ``seed``; after, it is back where it was (an
    in-process evaluation leaves its caller's draws alone). The policies evaluate on the CPU."""
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(seed)
        yield


class PolicyWorker:
    """A loaded actor wrapped as a chunk executor, with the views and frame size it expects.

    Args:
        actor: the flow-matching actor.
        config: its config.
        replan_every: executed actions between actor calls.

    Keyword Args:
        precision: of the actor's passes: a resolved :class:`~dlam.precision.Precision` or a
            setting (``"auto"``, ``"bf16"``, ``"fp32"``; resolved here without logging).
        compile_actor: :meth:`~dlam.modules.FlowMatchingActor.compile_for_inference` first
            (the first chunk of the first episode then compiles).
    """

    def __init__(
        self,
        actor: FlowMatchingActor,
        config: FlowActorConfig,
        replan_every: int,
        *,
        precision: Precision | str = "auto",
        compile_actor: bool = False,
    ) -> None:
        if isinstance(precision, str):
            precision = resolve_precision(precision, "cpu", announce=False)
        self.config = config
        self.precision = precision
        if compile_actor:
            actor.compile_for_inference()
        self.policy = chunk_executor(actor, horizon=config.horizon, replan_every=replan_every)


def init_policy_worker(
    checkpoint: str, replan_every: int, num_threads: int, precision: str, compile_actor: bool
) -> PolicyWorker:
    """A worker process's state: the policy of ``checkpoint`` on ``num_threads`` threads.

    Args:
        checkpoint: a policy checkpoint (see :func:`~dlam.training.load_policy`).
        replan_every: executed actions between actor calls.
        num_threads: torch threads of the worker.
        precision: of the actor's passes (``"auto"``, ``"bf16"``, ``"fp32"``).
        compile_actor: compile the actor for inference first.
    """
    torch.set_num_threads(num_threads)
    loaded = load_policy(checkpoint)
    return PolicyWorker(
        loaded.actor, loaded.config, replan_every, precision=precision, compile_actor=compile_actor
    )


def run_episode(worker: PolicyWorker, job: EpisodeJob) -> EpisodeOutcome:
    """Roll ``worker``'s policy for one episode of ``job`` (the env seeded with ``job.seed``,
    the flow's noise with :func:`episode_noise_seed`; the chunk queue starts empty)."""
    cfg = worker.config
    env = None
    try:
        env = make_metaworld_env_from_preset(
            job.env_preset,
            job.task,
            cameras=list(cfg.views),
            resolution=cfg.image_size,
            max_episode_steps=job.max_steps,
            seed=job.seed,
        )
        env.append_transform(InitTracker())
        worker.policy.reset()
        noise_seed = episode_noise_seed(job.seed, job.task, job.episode)
        with seeded_torch(noise_seed), torch.no_grad(), worker.precision.autocast():
            rollout = env.rollout(job.max_steps, worker.policy, break_when_any_done=True)
        success = bool(rollout["next", SUCCESS_KEY].any())
        frames = rollout.get(image_key(cfg.views[0])) if job.record else None
        return EpisodeOutcome(success, None, frames, rollout.get(ACTION_KEY).float())
    except Exception as err:  # a crashed episode is a failure with its reason
        return EpisodeOutcome(False, f"{type(err).__name__}: {err}", None)
    finally:
        if env is not None:
            env.close()
