"""The main job of ``make demo``: collect a little MetaWorld video, pretrain DLAM, evaluate it.

Three stages, each the project's own recipe with small overrides, run one after the other with
their progress bars; every stage resumes or skips what an earlier run of the demo already finished,
so an interrupted demo continues where it stopped::

    python -m dlam.recipes.demo                      # into runs/demo
    python -m dlam.recipes.demo --out /tmp/demo --steps 200

At the end it prints where ``report.md`` and ``metrics.json`` are. The budget is sized for a
2-core CPU (well under 15 minutes); at this scale the latent is expected to be collapsed, and the
report says so in words when it is.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time
from pathlib import Path

from dlam.precision import PRECISIONS, resolve_precision

__all__ = ["demo_stages", "main"]

DEMO_TASKS = ("reach", "button-press", "drawer-open", "door-open")


def demo_stages(
    out: Path,
    *,
    steps: int,
    episodes: int,
    batch_size: int,
    precision: str = "auto",
    threads: int | None = None,
) -> list[list[str]]:
    """The command lines of the three stages (``python -m <recipe> <overrides>``); ``precision``
    (``auto``, ``bf16``, ``fp32``) reaches pretraining and evaluation, ``threads`` (``None``:
    torch's default, every core) pretraining."""
    data = out / "data"
    return [
        [
            "dlam.recipes.collect",
            f"data.path={data}",
            f"data.tasks=[{','.join(DEMO_TASKS)}]",
            f"data.episodes_per_task={episodes}",
            "data.max_episode_steps=150",
            "data.cameras=[corner2]",
            "data.heldout_fraction=0.2",
        ],
        [
            "dlam.recipes.pretrain",
            "model=dlam",
            "data=metaworld",
            f"data.path={data}",
            "sampler.gaps=10",
            f"trainer.steps={steps}",
            f"trainer.batch_size={batch_size}",
            f"trainer.precision={precision}",
            f"trainer.num_threads={'null' if threads is None else threads}",
            f"trainer.checkpoint_every={max(steps // 4, 1)}",
            f"trainer.log_every={max(steps // 20, 1)}",
            f"optim.warmup_steps={max(steps // 10, 1)}",
            "optim.lr=5e-4",
            f"output_dir={out / 'pretrain'}",
            "resume=true",
        ],
        [
            "dlam.recipes.evaluate",
            f"checkpoint={out / 'pretrain'}",
            f"data_path={data}",
            "camera=corner2",
            "num_windows=64",
            f"precision={precision}",
            f"output_dir={out / 'evaluate'}",
        ],
    ]


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", type=Path, default=Path("runs/demo"))
    parser.add_argument("--steps", type=int, default=400, help="pretraining steps")
    parser.add_argument("--batch-size", type=int, default=16, help="triplets per step")
    parser.add_argument("--episodes", type=int, default=5, help="expert episodes per task")
    parser.add_argument(
        "--threads",
        type=int,
        default=None,
        help="pretraining threads (default: every core; 1 on a machine busy with other jobs, "
        "where spinning OpenMP threads make two slower than one)",
    )
    parser.add_argument(
        "--precision",
        choices=PRECISIONS,
        default="auto",
        help="auto: bf16 autocast where the hardware multiplies bf16 natively, else fp32",
    )
    args = parser.parse_args(argv)

    env = dict(os.environ)
    env.setdefault("MUJOCO_GL", "osmesa")
    env.setdefault("PYOPENGL_PLATFORM", "osmesa")
    stages = demo_stages(
        args.out,
        steps=args.steps,
        episodes=args.episodes,
        batch_size=args.batch_size,
        precision=args.precision,
        threads=args.threads,
    )
    print(f"[demo] {resolve_precision(args.precision, 'cpu', announce=False)}", flush=True)
    names = ("collect MetaWorld expert video", "pretrain dlam", "evaluate on held-out windows")
    start = time.perf_counter()
    for i, (name, stage) in enumerate(zip(names, stages, strict=True), 1):
        print(f"\n[demo {i}/3] {name}: python -m {' '.join(stage)}", flush=True)
        result = subprocess.run([sys.executable, "-m", *stage], env=env)
        if result.returncode:
            sys.exit(f"[demo] stage {i} ({name}) failed with exit code {result.returncode}")
    report = args.out / "evaluate"
    minutes = (time.perf_counter() - start) / 60
    print(f"\n[demo] done in {minutes:.1f} min")
    print(f"[demo] report:  {report / 'report.md'}")
    print(f"[demo] metrics: {report / 'metrics.json'}")


if __name__ == "__main__":
    main()
