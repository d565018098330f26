"""The main job of ``make demo``: pretrain DLAM where its latent is used, evaluate it, show it.

Two stages, each the project's own recipe under the ``synthetic_pan`` preset (a camera panning
over a random texture, every transition a known displacement; ``dlam/configs/preset/``): pretrain
``dlam``, then evaluate it on held-out windows of a video of another seed. The demo uses the
synthetic benchmark because it is where the latent carries the transition inside the demo's
budget: on MetaWorld the setting in which it does (``preset=metaworld_wrist``) needs about 3000
steps, over half an hour on a 2-core CPU, and third-person MetaWorld video at this scale gives a
collapsed latent (``preset=paper``). Every stage resumes what an earlier run finished::

    python -m dlam.recipes.demo                      # into runs/demo
    python -m dlam.recipes.demo --out /tmp/demo --steps 300

``report.md`` opens with source | target | decoded with the true z | with z = 0 | with another
window's z for a few held-out windows, then the gaps and the verdict, the residual curves, σ and
ρ. The demo ends with the report's path and a one-line summary, and exits with status 1 when the
latent is not used (a gap over z = 0 or over another window's z under :data:`MIN_GAP_DB`).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from dlam.precision import PRECISIONS, resolve_precision

__all__ = ["DEMO_PRESET", "MIN_GAP_DB", "demo_stages", "main", "summary_line"]

#: The preset of both stages.
DEMO_PRESET = "synthetic_pan"
#: The demo's latent counts as used when both gaps (dB, averaged over spans) reach this.
MIN_GAP_DB = 1.0


def demo_stages(
    out: Path,
    *,
    steps: int,
    batch_size: int,
    precision: str = "auto",
    threads: int | None = None,
) -> list[list[str]]:
    """The command lines of the two stages (``python -m <recipe> <overrides>``); ``precision``
    (``auto``, ``bf16``, ``fp32``) reaches both, ``threads`` (``None``: torch's default, every
    core) pretraining."""
    pretrain = out / "pretrain"
    return [
        [
            "dlam.recipes.pretrain",
            f"preset={DEMO_PRESET}",
            "model=dlam",
            f"trainer.steps={steps}",
            f"trainer.batch_size={batch_size}",
            f"trainer.precision={precision}",
            f"trainer.num_threads={'null' if threads is None else threads}",
            f"trainer.checkpoint_every={max(steps // 4, 1)}",
            f"trainer.log_every={max(steps // 20, 1)}",
            f"trainer.eval_every={max(steps // 6, 1)}",
            f"output_dir={pretrain}",
            "resume=true",
        ],
        [
            "dlam.recipes.evaluate",
            f"preset={DEMO_PRESET}",
            f"checkpoint={pretrain}",
            "name=dlam",
            f"precision={precision}",
            f"output_dir={out / 'evaluate'}",
        ],
    ]


def summary_line(metrics: Mapping[str, Any]) -> tuple[str, bool]:
    """One line on an evaluation's ``metrics.json``, and whether its latent is used.

    Used means both gaps (true z over z = 0, true z over another window's z; PSNR in dB averaged
    over the evaluated spans) reach :data:`MIN_GAP_DB`.
    """
    inf, var = metrics["informativeness"], metrics["variance"]
    zero, other = inf["gap_zero_db_mean"], inf["gap_shuffled_db_mean"]
    used = zero >= MIN_GAP_DB and other >= MIN_GAP_DB
    sigma = (var.get("sigma") or {}).get("mean")
    parts = [
        f"latent {'used' if used else 'NOT used'}: true z beats z = 0 by {zero:+.2f} dB and "
        f"another window's z by {other:+.2f} dB (threshold {MIN_GAP_DB:.1f} dB)",
        f"σ {sigma:.3f}" if sigma is not None else "σ n/a",
        f"ρ {metrics['model']['rho']:+.4f}",
    ]
    return "; ".join(parts), used


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", type=Path, default=Path("runs/demo"))
    parser.add_argument("--steps", type=int, default=600, help="pretraining steps")
    parser.add_argument("--batch-size", type=int, default=16, help="triplets per step")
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

    stages = demo_stages(
        args.out,
        steps=args.steps,
        batch_size=args.batch_size,
        precision=args.precision,
        threads=args.threads,
    )
    print(f"[demo] {resolve_precision(args.precision, 'cpu', announce=False)}", flush=True)
    names = (f"pretrain dlam (preset={DEMO_PRESET})", "evaluate on held-out windows")
    start = time.perf_counter()
    for i, (name, stage) in enumerate(zip(names, stages, strict=True), 1):
        print(f"\n[demo {i}/{len(stages)}] {name}: python -m {' '.join(stage)}", flush=True)
        result = subprocess.run([sys.executable, "-m", *stage], env=dict(os.environ))
        if result.returncode:
            sys.exit(f"[demo] stage {i} ({name}) failed with exit code {result.returncode}")
    report = args.out / "evaluate"
    line, used = summary_line(json.loads((report / "metrics.json").read_text()))
    minutes = (time.perf_counter() - start) / 60
    print(f"\n[demo] done in {minutes:.1f} min")
    print(f"[demo] report:  {report / 'report.md'}")
    print(f"[demo] {line}")
    if not used:
        sys.exit(1)


if __name__ == "__main__":
    main()
