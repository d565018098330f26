"""One LIBERO evaluation trial of a flow-matching policy, runnable in a worker process.

:func:`run_libero_episode` is what :func:`dlam.eval.worker_pool.run_jobs` calls per trial: it
takes the task's env from the worker (built once per task from the protocol's env preset and
kept for the task's following trials), resets it to the trial's fixed init state (then the
preset's dummy-action wait), rolls the policy (only actions are executed, through the chunk
queue, re-planning every ``replan_every`` steps) and returns whether the task succeeded. A
simulation that raises is a failure with its reason, never an exception (and the env is
rebuilt for the next trial); a simulator that kills or hangs its worker is handled by
``run_jobs``.

Every trial seeds the simulator (``env.set_seed``) with its job's seed and draws the flow's noise
inside :func:`~dlam.eval.policy_rollout.seeded_torch` seeded by
:func:`~dlam.eval.policy_rollout.episode_noise_seed` of that seed, its suite and task and its
trial index, so its outcome does not depend on which worker ran it or what ran before (and an
in-process evaluation leaves its caller's RNG alone).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import torch
from torchrl.envs import EnvBase, InitTracker, TransformedEnv

from dlam.envs.libero import make_libero_env_from_preset
from dlam.eval.policy_rollout import (
    EpisodeOutcome,
    PolicyWorker,
    episode_noise_seed,
    init_policy_worker,
    seeded_torch,
)
from dlam.keys import ACTION_KEY, SUCCESS_KEY, image_key

__all__ = ["LiberoEpisodeJob", "LiberoPolicyWorker", "init_libero_worker", "run_libero_episode"]

#: ``make_env(preset, suite, task_id, **kwargs) -> LiberoTaskEnv``, the signature of
#: :func:`dlam.envs.make_libero_env_from_preset` (the default).
EnvFactory = Callable[..., EnvBase]


@dataclass(frozen=True)
class LiberoEpisodeJob:
    """One trial.

    Attributes:
        suite: the LIBERO suite. task_id: the task's index in it.
        trial: the trial's index among the task's trials.
        init_state_id: the fixed init state it starts from.
        env_preset: the :data:`~dlam.envs.LIBERO_PRESETS` entry.
        max_steps: policy steps before truncation (the dummy-action wait is not counted).
        seed: seed of the simulator (and, with the task and trial, of the flow's noise).
        record: return the first view's frames (for a video).
        env_overrides: ``(name, value)`` pairs replacing the preset's env settings (e.g.
            ``(("shadows", False),)``); recorded in the results.
    """

    suite: str
    task_id: int
    trial: int
    init_state_id: int
    env_preset: str
    max_steps: int
    seed: int
    record: bool = False
    env_overrides: tuple[tuple[str, Any], ...] = ()


class LiberoPolicyWorker:
    """A :class:`~dlam.eval.policy_rollout.PolicyWorker` plus the LIBERO env of its current task.

    The env renders the policy's views at its image size (the preset's render size, resized)
    and is kept while consecutive jobs share its suite, task, preset, step limit and overrides.

    Args:
        policy: the chunk-executing policy and its config.

    Keyword Args:
        make_env: the env factory (default: :func:`dlam.envs.make_libero_env_from_preset`); a
            top-level function when workers run in processes.
    """

    def __init__(self, policy: PolicyWorker, *, make_env: EnvFactory | None = None) -> None:
        self.policy = policy
        self.make_env = make_env or make_libero_env_from_preset
        self._env: TransformedEnv | None = None
        self._env_key: tuple | None = None

    def env_for(self, job: LiberoEpisodeJob) -> TransformedEnv:
        """The env of ``job``'s task (built on first use), with an ``InitTracker``."""
        key = (job.env_preset, job.suite, job.task_id, job.max_steps, job.env_overrides)
        if self._env is None or key != self._env_key:
            self.close()
            cfg = self.policy.config
            env = self.make_env(
                job.env_preset,
                job.suite,
                job.task_id,
                **{
                    "cameras": list(cfg.views),
                    "resolution": cfg.image_size,
                    "max_episode_steps": job.max_steps,
                    "init_state_mode": "fixed",
                    "init_state_id": job.init_state_id,
                    **dict(job.env_overrides),
                },
            )
            self._env, self._env_key = TransformedEnv(env, InitTracker()), key
        return self._env

    def close(self) -> None:
        """Closes the current env (the next job builds its own)."""
        if self._env is not None:
            env, self._env, self._env_key = self._env, None, None
            try:
                env.close()
            except Exception:  # a broken simulator may not close cleanly; it is dropped anyway
                pass


def init_libero_worker(
    checkpoint: str,
    replan_every: int,
    num_threads: int,
    precision: str,
    compile_actor: bool,
    make_env: EnvFactory | None,
) -> LiberoPolicyWorker:
    """A worker process's state: the policy of ``checkpoint`` and room for one LIBERO env.

    Args:
        checkpoint, replan_every, num_threads, precision, compile_actor: as
            :func:`~dlam.eval.policy_rollout.init_policy_worker`.
        make_env: the env factory (``None``: :func:`dlam.envs.make_libero_env_from_preset`).
    """
    policy = init_policy_worker(checkpoint, replan_every, num_threads, precision, compile_actor)
    return LiberoPolicyWorker(policy, make_env=make_env)


def run_libero_episode(worker: LiberoPolicyWorker, job: LiberoEpisodeJob) -> EpisodeOutcome:
    """Roll ``worker``'s policy for one trial of ``job`` (see the module docstring).

    Returns:
        :class:`~dlam.eval.policy_rollout.EpisodeOutcome`: ``success`` (the task's goal held
        at some step), ``error`` (why it crashed, else ``None``), when ``job.record`` the
        first view's frames uint8 ``[T, 3, H, W]``, and the executed actions ``[T, A]``.
    """
    cfg = worker.policy.config
    try:
        env = worker.env_for(job)
        env.base_env.set_init_state_id(job.init_state_id)
        env.set_seed(job.seed)
        worker.policy.policy.reset()
        noise_seed = episode_noise_seed(job.seed, f"{job.suite}/{job.task_id}", job.trial)
        with seeded_torch(noise_seed), torch.no_grad(), worker.policy.precision.autocast():
            rollout = env.rollout(job.max_steps, worker.policy.policy, break_when_any_done=True)
        success = bool(rollout["next", SUCCESS_KEY].any())
        frames = rollout.get(image_key(cfg.views[0])) if job.record else None
        return EpisodeOutcome(success, None, frames, rollout.get(ACTION_KEY).float())
    except Exception as err:  # a crashed trial is a failure with its reason
        worker.close()
        return EpisodeOutcome(False, f"{type(err).__name__}: {err}", None)
