"""Evaluate a trained policy on MetaWorld (per-task success, tier means, their macro average) or,
with ``benchmark=libero``, on the LIBERO suites (:mod:`dlam.eval.libero_benchmark`).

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
    # one suite, the LeRobot protocol, the fast render settings (a departure, recorded)
    python -m dlam.recipes.evaluate_policy checkpoint=... benchmark=libero protocol=lerobot \\
        suites=[libero_object] 'env_overrides={shadows: false, reflections: false}'
    # the ALAM protocol's seeds, episodes and re-planning, in the viewpoint the data were
    # collected from (data.env_preset, recorded in the checkpoint)
    python -m dlam.recipes.evaluate_policy checkpoint=... env_preset=trained
    # a policy whose data rendered differently (or a legacy checkpoint): evaluate anyway
    python -m dlam.recipes.evaluate_policy checkpoint=... allow_render_mismatch=true

The env must render the policy's cameras as its training data did: the checkpoint's render
description (camera poses, fovy, flips, resolution, render switches) is compared with the
evaluation env's and a difference is refused with the list of differing fields, unless
``allow_render_mismatch=true`` (recorded in ``results.json["render"]``).

Writes into ``output_dir``: ``results.json`` (protocol, checkpoint, per-task successes with Wilson
95 % intervals and crash reasons, group means, their average), ``results.md`` (the paper's Table 1
or Table 2 layout plus per-task rows) and ``videos/*.mp4`` of the first ``num_videos`` episodes
(:func:`dlam.eval.run_policy_benchmark`). An episode whose simulation raises (MuJoCo instability,
NaN state, ...) counts as a failure and its reason is recorded.
"""

from __future__ import annotations

from typing import Any

import hydra
import torch
from omegaconf import DictConfig, OmegaConf

from dlam.eval import make_policy_benchmark, run_policy_benchmark
from dlam.recipes import CONFIG_PATH

__all__ = ["main", "run"]


def run(config: dict[str, Any]) -> dict[str, Any]:
    """Evaluates as the composed ``evaluate_policy`` config (a plain dict) says.

    Raises:
        ValueError: on an unknown ``benchmark`` (the message lists the valid ones).
    """
    benchmark = make_policy_benchmark(config)
    if config["num_threads"]:
        torch.set_num_threads(config["num_threads"])
    return run_policy_benchmark(
        benchmark,
        config["checkpoint"],
        config["output_dir"],
        num_videos=config["num_videos"],
        num_workers=config["num_workers"],
        episode_timeout_s=config["episode_timeout_s"],
        precision=config["precision"],
        compile_actor=config["compile"],
        progress=config["progress"],
        allow_render_mismatch=config["allow_render_mismatch"],
    )


@hydra.main(config_path=CONFIG_PATH, config_name="evaluate_policy", version_base=None)
def main(cfg: DictConfig) -> None:
    """Entry point of ``python -m dlam.recipes.evaluate_policy``."""
    config = OmegaConf.to_container(cfg, resolve=True)
    report = run(config)
    print(f"average success: {report['average']:.4f} ({config['output_dir']}/results.md)")


if __name__ == "__main__":
    main()
