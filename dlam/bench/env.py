"""MetaWorld env throughput: raw MetaWorld + MuJoCo renderer vs our TorchRL env.

Usage::

    MUJOCO_GL=osmesa python -m dlam.bench env --task reach --cameras corner2 gripperPOV \\
        --resolution 64 --steps 300 [--dataset PATH]

Both loops do the same work per step: one MetaWorld step with the same random action, then
every camera rendered with the same settings (one renderer, shadows and multisampling off,
corner cameras flipped) into ``[3, H, W]`` uint8 frames; episodes restart when they end. The
raw loop calls gymnasium and ``mujoco.Renderer`` directly; ours steps
:func:`~dlam.envs.make_metaworld_env` with ``step_and_maybe_reset`` (the collector loop). The
two alternate in chunks of ``--chunk`` steps so that both see the same load on a shared
machine. Per-camera rates time the render calls alone. With ``--dataset``, the triplet
sampler of :mod:`dlam.data` is timed too. The last line is ``ratio=<ours / raw>``.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable, Sequence

import metaworld
import mujoco
import numpy as np
import torch

from dlam.bench.timing import machine_line
from dlam.envs import FLIPPED_CAMERAS, make_metaworld_env
from dlam.envs.metaworld_tasks import TASK_SUFFIX, canonical_task, validate_cameras
from dlam.keys import ACTION_KEY

__all__ = ["RawMetaWorld", "main"]


class RawMetaWorld:
    """The baseline: a MetaWorld gymnasium env and one plain ``mujoco.Renderer``."""

    def __init__(self, task: str, cameras: Sequence[str], resolution: int, seed: int) -> None:
        self.env = metaworld.make_mt_envs(canonical_task(task) + TASK_SUFFIX, seed=seed)
        model = self.env.unwrapped.model
        model.vis.quality.shadowsize = 0
        model.vis.quality.offsamples = 0
        model.vis.global_.offwidth = model.vis.global_.offheight = resolution
        self.renderer = mujoco.Renderer(model, resolution, resolution)
        self.buffer = np.empty((resolution, resolution, 3), np.uint8)
        self.cameras = tuple(cameras)
        self.env.reset()

    def render(self, camera: str) -> np.ndarray:
        """One ``uint8 [3, H, W]`` frame, the right way up."""
        self.renderer.update_scene(self.env.unwrapped.data, camera=camera)
        self.renderer.render(out=self.buffer)
        chw = self.buffer.transpose(2, 0, 1)
        return np.ascontiguousarray(chw[:, ::-1, ::-1] if camera in FLIPPED_CAMERAS else chw)

    def step(self, action: np.ndarray) -> list[np.ndarray]:
        """Steps (restarting finished episodes) and renders every camera."""
        _, _, terminated, truncated, _ = self.env.step(action)
        if terminated or truncated:
            self.env.reset()
        return [self.render(camera) for camera in self.cameras]

    def close(self) -> None:
        self.renderer.close()
        self.env.close()


def _timed_alternating(
    loops: dict[str, Callable[[int], object]], steps: int, chunk: int
) -> tuple[dict[str, float], dict[str, float]]:
    """Runs each ``loop(n)`` for ``steps`` steps in alternating chunks.

    Returns:
        ``(wall seconds, process CPU seconds)`` spent in each loop.
    """
    wall, cpu = dict.fromkeys(loops, 0.0), dict.fromkeys(loops, 0.0)
    for begin in range(0, steps, chunk):
        n = min(chunk, steps - begin)
        for name, loop in loops.items():
            start, start_cpu = time.perf_counter(), time.process_time()
            loop(n)
            wall[name] += time.perf_counter() - start
            cpu[name] += time.process_time() - start_cpu
    return wall, cpu


def _sampling_line(dataset: str | None) -> str:
    if dataset is None:
        return "triplet sampling: skipped (pass --dataset PATH)"
    try:
        from dlam.data import benchmark_sampling
    except ImportError:
        return "triplet sampling: skipped (dlam.data has no benchmark_sampling)"
    return f"triplet sampling: {benchmark_sampling(dataset):.1f} triplets/s"


def main(argv: Sequence[str] | None = None) -> None:
    """Runs the benchmark and prints its report; the last line is ``ratio=<ours / raw>``."""
    parser = argparse.ArgumentParser(
        prog="python -m dlam.bench env",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--task", default="reach")
    parser.add_argument("--cameras", nargs="+", default=["corner2", "gripperPOV"])
    parser.add_argument("--resolution", type=int, default=64)
    parser.add_argument("--steps", type=int, default=300)
    parser.add_argument("--chunk", type=int, default=25, help="steps per alternation")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--dataset", default=None, help="dataset for the triplet sampler")
    args = parser.parse_args(argv)
    task, cameras = canonical_task(args.task), validate_cameras(args.cameras)
    print(machine_line())
    print(
        f"task={task} cameras={','.join(cameras)} resolution={args.resolution} steps={args.steps}"
    )

    raw = RawMetaWorld(task, cameras, args.resolution, args.seed)
    env = make_metaworld_env(task, cameras=cameras, resolution=args.resolution, seed=args.seed)
    actions = np.random.default_rng(args.seed).uniform(-1, 1, (args.steps, 4)).astype(np.float32)
    action_tensors = torch.from_numpy(actions)
    state = {"raw": 0, "ours": 0, "td": env.reset()}

    def raw_loop(n: int) -> None:
        for _ in range(n):
            raw.step(actions[state["raw"] % args.steps])
            state["raw"] += 1

    def ours_loop(n: int) -> None:
        td = state["td"]
        for _ in range(n):
            td.set(ACTION_KEY, action_tensors[state["ours"] % args.steps])
            _, td = env.step_and_maybe_reset(td)
            state["ours"] += 1
        state["td"] = td

    raw_loop(5), ours_loop(5)  # warm-up
    seconds, cpu_seconds = _timed_alternating(
        {"raw": raw_loop, "ours": ours_loop}, args.steps, args.chunk
    )
    cores = sum(cpu_seconds.values()) / sum(seconds.values())

    renderer = env.transform[-1].renderer
    render_loops = {}
    for index, camera in enumerate(cameras):
        render_loops[f"raw {camera}"] = lambda n, c=camera: [raw.render(c) for _ in range(n)]
        render_loops[f"ours {camera}"] = lambda n, i=index: [
            renderer.render_camera(i) for _ in range(n)
        ]
    render_seconds, render_cpu_seconds = _timed_alternating(render_loops, args.steps, args.chunk)
    raw.close()
    env.close()

    raw_fps, ours_fps = args.steps / seconds["raw"], args.steps / seconds["ours"]
    for name, fps in (("raw  metaworld", raw_fps), ("ours torchrl  ", ours_fps)):
        print(
            f"{name} step+render: {fps:.1f} steps/s ({fps * len(cameras):.1f} frames/s over "
            f"{len(cameras)} camera(s))"
        )
    for who in ("raw", "ours"):
        rates = " ".join(
            f"{camera}={args.steps / render_seconds[f'{who} {camera}']:.1f}"
            f" ({args.steps / render_cpu_seconds[f'{who} {camera}']:.1f} per cpu-s)"
            for camera in cameras
        )
        print(f"per-camera render frames/s, {who:4s}: {rates}")
    print(
        f"cpu cores busy in the step loops (process time / wall): {cores:.2f}; "
        "below 1 means the machine is shared"
    )
    print(_sampling_line(args.dataset))
    print(f"ratio={ours_fps / raw_fps:.2f}")


if __name__ == "__main__":
    main()
