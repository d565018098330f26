"""LIBERO env throughput: raw LIBERO env vs our TorchRL env, default vs fast rendering.

Usage (needs the ``libero`` extra and ``python -m dlam.envs.libero_setup``)::

    MUJOCO_GL=osmesa python -m dlam.bench libero-env --suite libero_spatial --task-id 0 \\
        --resolution 128 --steps 60

Both envs render both cameras (agent view and wrist) at ``--resolution`` px. Per step, the raw
loop calls LIBERO's ``OffScreenRenderEnv.step`` and turns both frames into rotated ``uint8
[3, H, W]`` tensors (the work our env does too); ours steps
:func:`~dlam.envs.make_libero_env` with ``step_and_maybe_reset`` (the collector loop). Each
runs under robosuite's default rendering (shadows and reflections on) and the fast settings
(both off); the four loops alternate in chunks of ``--chunk`` steps so that they see the same
load on a shared machine, and the ratios below come from this one run. Episodes are long
enough that no reset falls inside the timed steps; one soft and one hard reset (with init
state and the 10-step wait) are timed separately. The last line is ``ratio=<ours / raw, fast
settings>``.
"""

from __future__ import annotations

import argparse
import os
import time
from collections.abc import Sequence

import numpy as np
import torch

from dlam.bench.env import _timed_alternating
from dlam.bench.timing import machine_line
from dlam.envs._robosuite_common import (
    apply_render_flags,
    make_render_context_current,
    read_camera,
)
from dlam.envs.libero import LIBERO_CAMERAS, make_libero_env
from dlam.keys import ACTION_KEY

__all__ = ["RawLibero", "main"]


class RawLibero:
    """The baseline: LIBERO's own ``OffScreenRenderEnv`` at its init state 0, no wrapper."""

    def __init__(self, suite: str, task_id: int, resolution: int, hard_reset: bool) -> None:
        from libero.libero import benchmark, get_libero_path
        from libero.libero.envs import OffScreenRenderEnv

        task = benchmark.get_benchmark_dict()[suite]().get_task(task_id)
        self.env = OffScreenRenderEnv(
            bddl_file_name=os.path.join(
                get_libero_path("bddl_files"), task.problem_folder, task.bddl_file
            ),
            camera_names=list(LIBERO_CAMERAS),
            camera_heights=resolution,
            camera_widths=resolution,
            hard_reset=hard_reset,
        )
        path = os.path.join(
            get_libero_path("init_states"), task.problem_folder, task.init_states_file
        )
        self.init_state = torch.load(path, weights_only=False)[0]
        self.reset()

    def reset(self) -> None:
        """Reset, init state 0 and the 10-step dummy-action wait."""
        make_render_context_current(self.env.sim)
        self.env.reset()
        make_render_context_current(self.env.sim)
        self.env.set_init_state(self.init_state)
        for _ in range(10):
            self.env.step(np.array([0.0] * 6 + [-1.0]))

    def step(self, action: np.ndarray) -> list[torch.Tensor]:
        """One step; both frames as rotated ``uint8 [3, H, W]`` tensors."""
        obs, _, _, _ = self.env.step(action)
        return [read_camera(obs[f"{c}_image"], orientation="rotate180") for c in LIBERO_CAMERAS]

    def close(self) -> None:
        self.env.close()


def main(argv: Sequence[str] | None = None) -> None:
    """Runs the benchmark and prints its report; the last line is ``ratio=<ours / raw>``."""
    parser = argparse.ArgumentParser(
        prog="python -m dlam.bench libero-env",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--suite", default="libero_spatial")
    parser.add_argument("--task-id", type=int, default=0)
    parser.add_argument("--resolution", type=int, default=128)
    parser.add_argument("--steps", type=int, default=60, help="timed steps per loop")
    parser.add_argument("--chunk", type=int, default=10, help="steps per alternation")
    parser.add_argument("--seed", type=int, default=7)
    args = parser.parse_args(argv)
    print(machine_line())
    print(
        f"suite={args.suite} task_id={args.task_id} cameras={','.join(LIBERO_CAMERAS)} "
        f"resolution={args.resolution} steps={args.steps}"
    )

    start = time.perf_counter()
    ours = make_libero_env(
        args.suite,
        args.task_id,
        resolution=args.resolution,
        seed=args.seed,
        max_episode_steps=4 * args.steps + 50,
    )
    build_ours = time.perf_counter() - start
    start = time.perf_counter()
    raw = RawLibero(args.suite, args.task_id, args.resolution, hard_reset=True)
    build_raw = time.perf_counter() - start

    start = time.perf_counter()
    td = ours.reset()
    soft_reset = time.perf_counter() - start
    start = time.perf_counter()
    raw.reset()
    hard_reset = time.perf_counter() - start

    # small random actions keep the arm near the table; both envs get the same ones
    rng = np.random.default_rng(args.seed)
    actions = (0.3 * rng.uniform(-1, 1, (args.steps, 7))).astype(np.float32)
    actions[:, -1] = np.sign(actions[:, -1])
    action_tensors = torch.from_numpy(actions)
    counters = {"raw": 0, "ours": 0}
    state = {"td": td}

    def raw_loop(fast: bool):
        def run(n: int) -> None:
            make_render_context_current(raw.env.sim)
            apply_render_flags(raw.env.sim, shadows=not fast, reflections=not fast)
            for _ in range(n):
                raw.step(actions[counters["raw"] % args.steps].astype(np.float64))
                counters["raw"] += 1

        return run

    def ours_loop(fast: bool):
        def run(n: int) -> None:
            apply_render_flags(ours._env.sim, shadows=not fast, reflections=not fast)
            td = state["td"]
            for _ in range(n):
                td.set(ACTION_KEY, action_tensors[counters["ours"] % args.steps])
                _, td = ours.step_and_maybe_reset(td)
                counters["ours"] += 1
            state["td"] = td

        return run

    loops = {
        "raw default": raw_loop(False),
        "ours default": ours_loop(False),
        "raw fast": raw_loop(True),
        "ours fast": ours_loop(True),
    }
    for loop in loops.values():  # warm-up
        loop(2)
    seconds, cpu_seconds = _timed_alternating(loops, args.steps, args.chunk)
    cores = sum(cpu_seconds.values()) / sum(seconds.values())
    raw.close()
    ours.close()

    rate = {name: args.steps / value for name, value in seconds.items()}
    print(
        f"build: ours {build_ours:.1f} s, raw {build_raw:.1f} s; reset + init state + 10-step "
        f"wait: soft (ours) {soft_reset:.2f} s, hard (raw default) {hard_reset:.2f} s"
    )
    for name, value in rate.items():
        print(f"{name:12s} step + 2 cameras: {value:.2f} steps/s ({1000 / value:.0f} ms/step)")
    print(
        f"fast / default: raw {rate['raw fast'] / rate['raw default']:.2f}, "
        f"ours {rate['ours fast'] / rate['ours default']:.2f}"
    )
    print(
        f"ours / raw: default {rate['ours default'] / rate['raw default']:.2f}, "
        f"fast {rate['ours fast'] / rate['raw fast']:.2f}"
    )
    print(
        f"cpu cores busy in the step loops (process time / wall): {cores:.2f}; "
        "below 1 means the machine is shared"
    )
    print(f"ratio={rate['ours fast'] / rate['raw fast']:.2f}")


if __name__ == "__main__":
    main()
