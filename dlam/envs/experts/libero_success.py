"""Success of the scripted LIBERO pick-and-place expert
(:class:`~dlam.envs.experts.libero.LiberoPickPlaceExpert`) over fixed init states.

Usage (needs the ``libero`` extra; no cameras are rendered)::

    python -m dlam.envs.libero_experts --suite libero_object libero_spatial --init-states 0:5

One line per task: success rate, mean episode length over all episodes and over the successful
ones, wall time, and the failed init states with the phase each ended in; then the averages.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence

import numpy as np

from dlam.envs.experts.libero import PICK_PLACE_PHASES, LiberoPickPlaceExpert
from dlam.envs.libero import LIBERO_SUITES
from dlam.keys import SUCCESS_KEY

__all__ = ["main", "measure"]


def _parse_tasks(text: str, n_tasks: int) -> list[int]:
    if text == "all":
        return list(range(n_tasks))
    return [int(part) for part in text.split(",")]


def _parse_range(text: str) -> list[int]:
    if ":" in text:
        start, stop = text.split(":")
        return list(range(int(start), int(stop)))
    return [int(part) for part in text.split(",")]


def measure(
    suite: str, tasks: Sequence[int], init_states: Sequence[int], max_steps: int, seed: int = 7
) -> list[float]:
    """Runs the expert on each task over fixed init states and prints one line per task.

    The episode from init state ``i`` is seeded with ``seed + i`` (the fixtures' placement is
    drawn at every reset and is not part of the init state), so its outcome does not depend on
    the episodes run before it in the same env.

    Each line gives the success rate, the mean episode length over all episodes and over the
    successful ones, the wall time, and the failed init states with the phase each ended in.

    Args:
        suite: a suite of :data:`~dlam.envs.libero.LIBERO_SUITES`.
        tasks: task ids.
        init_states: fixed init state ids (one episode each).
        max_steps: the step limit of an episode (after the 10-step dummy-action wait).
        seed: the base seed. Defaults to ``7`` (the openpi protocol's).

    Returns:
        The success rate of every task, in ``tasks`` order.
    """
    from dlam.envs.libero import make_libero_env

    rates = []
    for task in tasks:
        task_start = time.perf_counter()
        env = make_libero_env(suite, task, cameras=(), privileged=True, max_episode_steps=max_steps)
        expert = LiberoPickPlaceExpert.from_env(env)
        outcomes, steps, failures = [], [], []
        for init in init_states:
            env.set_init_state_id(init)
            env.set_seed(seed + init)
            rollout = env.rollout(max_steps, expert, break_when_any_done=True)
            success = bool(rollout["next", SUCCESS_KEY].any())
            outcomes.append(success)
            steps.append(rollout.shape[0])
            if not success:
                last = PICK_PLACE_PHASES[int(expert.phase(rollout[-1]["next"]))]
                failures.append(f"{init}:{last}")
        env.close()
        rates.append(sum(outcomes) / len(outcomes))
        won = [n for n, ok in zip(steps, outcomes, strict=True) if ok]
        print(
            f"{suite} task {task}: {rates[-1]:6.1%} ({sum(outcomes)}/{len(outcomes)})  "
            f"mean steps {np.mean(steps):5.1f} (successes {np.mean(won) if won else 0:5.1f})  "
            f"{time.perf_counter() - task_start:5.0f} s  failed (init:last phase) "
            f"{', '.join(failures) or '-'}  | {env.instruction}",
            flush=True,
        )
    return rates


def main(argv: Sequence[str] | None = None) -> int:
    """Measures the expert's success over fixed init states (one line per task, averages).

    Returns:
        ``0``.
    """
    from dlam.envs.libero import LIBERO_PRESETS

    parser = argparse.ArgumentParser(
        prog="python -m dlam.envs.libero_experts", description=main.__doc__
    )
    parser.add_argument(
        "--suite", nargs="+", default=["libero_object"], choices=sorted(LIBERO_SUITES)
    )
    parser.add_argument("--tasks", default="all", help='"all" or comma-separated task ids')
    parser.add_argument(
        "--init-states", default="0:5", help='"start:stop" or comma-separated init state ids'
    )
    parser.add_argument(
        "--max-steps",
        type=int,
        default=None,
        help="step limit (default: the openpi preset's for the suite)",
    )
    args = parser.parse_args(argv)
    inits = _parse_range(args.init_states)
    start, averages = time.perf_counter(), {}
    for suite in args.suite:
        tasks = _parse_tasks(args.tasks, LIBERO_SUITES[suite])
        max_steps = args.max_steps or LIBERO_PRESETS["openpi"]["max_episode_steps"][suite]
        print(f"{suite}: tasks {tasks}, init states {inits}, max steps {max_steps}", flush=True)
        suite_start = time.perf_counter()
        averages[suite] = float(np.mean(measure(suite, tasks, inits, max_steps)))
        print(
            f"{suite} average {averages[suite]:.1%} over {len(tasks)} tasks x {len(inits)} "
            f"init states, {time.perf_counter() - suite_start:.0f} s",
            flush=True,
        )
    if len(averages) > 1:
        print(
            f"average over {len(averages)} suites {np.mean(list(averages.values())):.1%}, "
            f"{time.perf_counter() - start:.0f} s"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
