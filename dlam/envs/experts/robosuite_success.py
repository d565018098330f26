"""Success rates of the scripted robosuite experts (:mod:`dlam.envs.experts.robosuite`).

Usage (needs the ``libero`` extra; no cameras are rendered)::

    MUJOCO_GL=osmesa python -m dlam.envs.robosuite_expert_success \\
        --task Lift Stack PickPlaceCan --episodes 20 --seed 0

One line per task (:class:`ExpertStats`): success rate, episodes, mean steps to success,
episode length, wall time and, for every failed episode, its seed and the expert's phase at
its last step. Episode ``i`` is seeded with ``seed + i``
and ends at its first success. ``python -m dlam.envs.experts.robosuite_success`` runs the same
command line; no package ``__init__`` imports this module (so that ``-m`` runs it cleanly).
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from tensordict.nn import TensorDictModuleBase

from dlam.envs.experts.robosuite import (
    LiftExpertPolicy,
    PickPlaceCanExpertPolicy,
    StackExpertPolicy,
)
from dlam.envs.robosuite import RobosuiteTaskEnv, make_robosuite_env
from dlam.keys import SUCCESS_KEY

__all__ = ["EXPERT_EPISODE_STEPS", "ExpertStats", "main", "make_expert", "measure_expert"]

#: Episode length per task for :func:`measure_expert`: 2-3 times the experts' mean steps to
#: success (``docs/results/experts/robosuite.txt``).
EXPERT_EPISODE_STEPS: dict[str, int] = {"Lift": 150, "Stack": 250, "PickPlaceCan": 300}


def make_expert(task: str, env: RobosuiteTaskEnv, **kwargs: Any) -> TensorDictModuleBase:
    """The scripted expert of ``task`` for ``env`` (its goals read from the env where needed).

    Args:
        task: ``"Lift"``, ``"Stack"`` or ``"PickPlaceCan"``.
        env: a :class:`~dlam.envs.robosuite.RobosuiteTaskEnv` of that task.

    Keyword Args:
        **kwargs: keyword arguments of the expert.

    Raises:
        ValueError: on a task without an expert.
    """
    if task == "Lift":
        return LiftExpertPolicy(**kwargs)
    if task == "Stack":
        return StackExpertPolicy.from_env(env, **kwargs)
    if task == "PickPlaceCan":
        return PickPlaceCanExpertPolicy.from_env(env, **kwargs)
    raise ValueError(f"No scripted expert for {task!r}; experts: {list(EXPERT_EPISODE_STEPS)}.")


@dataclass(frozen=True)
class ExpertStats:
    """Success of one expert over seeded episodes (:func:`measure_expert`).

    Attributes:
        task: the robosuite task. episodes: episodes run. successes: episodes that reached
            the env's success flag. mean_steps: mean steps to the first success, over the
            successful episodes (``nan`` without any). max_episode_steps: the episode
            length. wall_s: wall time of all episodes, env creation included.
        failures: ``(seed, phase)`` of every failed episode, phase being the expert's phase
            at the last step (the expert's ``phase``, e.g.
            :meth:`~dlam.envs.experts.robosuite.PlaceExpertPolicy.phase`).
    """

    task: str
    episodes: int
    successes: int
    mean_steps: float
    max_episode_steps: int
    wall_s: float
    failures: tuple[tuple[int, int], ...] = ()

    @property
    def success_rate(self) -> float:
        """``successes / episodes``."""
        return self.successes / self.episodes

    def __str__(self) -> str:
        failures = " ".join(f"{seed}:{phase}" for seed, phase in self.failures) or "-"
        return (
            f"task={self.task} episodes={self.episodes} success_rate={self.success_rate:.2f} "
            f"({self.successes}/{self.episodes}) mean_steps={self.mean_steps:.1f} "
            f"max_steps={self.max_episode_steps} wall_s={self.wall_s:.1f} "
            f"failed_seed:last_phase={failures}"
        )


def measure_expert(
    task: str,
    *,
    episodes: int = 20,
    seed: int = 0,
    max_episode_steps: int | None = None,
) -> ExpertStats:
    """Runs the task's expert for ``episodes`` seeded episodes without cameras.

    Episode ``i`` seeds robosuite's placements with ``seed + i`` (the episode of
    ``make_robosuite_env(task, seed=seed + i)``) and ends at its first success
    (``terminate_on_success``) or after ``max_episode_steps``.

    Args:
        task: ``"Lift"``, ``"Stack"`` or ``"PickPlaceCan"``.

    Keyword Args:
        episodes: number of episodes. Defaults to ``20``.
        seed: seed of the first episode. Defaults to ``0``.
        max_episode_steps: episode length; defaults to :data:`EXPERT_EPISODE_STEPS`.

    Returns:
        The :class:`ExpertStats`.

    Raises:
        ValueError: on a task without an expert or a non-positive count.
    """
    if task not in EXPERT_EPISODE_STEPS:
        raise ValueError(f"No scripted expert for {task!r}; experts: {list(EXPERT_EPISODE_STEPS)}.")
    steps = EXPERT_EPISODE_STEPS[task] if max_episode_steps is None else int(max_episode_steps)
    if episodes <= 0 or steps <= 0:
        raise ValueError(
            f"episodes and max_episode_steps must be positive, got {episodes} and {steps}."
        )
    start = time.perf_counter()
    env = make_robosuite_env(
        task, cameras=[], max_episode_steps=steps, terminate_on_success=True, seed=None
    )
    try:
        expert = make_expert(task, env)
        lengths, failures = [], []
        for episode in range(episodes):
            env.set_seed(seed + episode)
            rollout = env.rollout(steps, expert, break_when_any_done=True)
            success = rollout["next", SUCCESS_KEY].reshape(-1)
            if success.any():
                lengths.append(int(success.nonzero()[0]) + 1)
            else:
                last = rollout[-1]["next"]
                phase = expert.phase(last[expert.in_keys[0]], last[expert.in_keys[1]])
                failures.append((seed + episode, int(phase)))
    finally:
        env.close()
    return ExpertStats(
        task=task,
        episodes=episodes,
        successes=len(lengths),
        mean_steps=sum(lengths) / len(lengths) if lengths else float("nan"),
        max_episode_steps=steps,
        wall_s=time.perf_counter() - start,
        failures=tuple(failures),
    )


def main(argv: Sequence[str] | None = None) -> list[ExpertStats]:
    """Command line: prints one :class:`ExpertStats` line per task and returns them."""
    parser = argparse.ArgumentParser(
        prog="python -m dlam.envs.robosuite_expert_success",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument(
        "--task",
        nargs="+",
        choices=list(EXPERT_EPISODE_STEPS),
        default=list(EXPERT_EPISODE_STEPS),
        help="tasks to measure (default: all)",
    )
    parser.add_argument("--episodes", type=int, default=20, help="episodes per task")
    parser.add_argument("--seed", type=int, default=0, help="seed of the first episode")
    parser.add_argument(
        "--max-episode-steps",
        type=int,
        default=None,
        help="episode length (default: per task, EXPERT_EPISODE_STEPS)",
    )
    args = parser.parse_args(argv)
    results = []
    for task in args.task:
        stats = measure_expert(
            task, episodes=args.episodes, seed=args.seed, max_episode_steps=args.max_episode_steps
        )
        print(stats, flush=True)
        results.append(stats)
    return results


if __name__ == "__main__":
    main()
