"""Evaluation: metrics, relation probes, span sweeps, informativeness, probes, plots, reports, and
the policy benchmarks (MetaWorld, LIBERO) behind one skeleton, and the open-loop replay of
collected demonstrations."""

import importlib
from typing import Any

from dlam.eval.action_probe import action_probe, fit_ridge, linear_probe, r2_score
from dlam.eval.benchmarks import POLICY_BENCHMARKS, get_policy_benchmark, make_policy_benchmark
from dlam.eval.comparison import write_comparison
from dlam.eval.informativeness import (
    CollapseThresholds,
    active_dimensions,
    collapse_verdict,
    constant_latent_reference,
    informativeness_report,
    latent_norms,
)
from dlam.eval.latents import WindowLatents, encode_windows, window_pairs
from dlam.eval.libero_benchmark import LiberoBenchmark, evaluate_libero_policy
from dlam.eval.libero_rollout import init_libero_worker
from dlam.eval.loading import (
    UNTRAINED_PREFIX,
    default_name,
    load_model,
    load_windows,
    settings_from_config,
    unique_names,
)
from dlam.eval.metaworld_benchmark import MetaWorldBenchmark, evaluate_policy
from dlam.eval.metrics import LPIPS_NOTE, change_mask, lpips_status, masked_psnr, psnr, ssim
from dlam.eval.model import EvalModel
from dlam.eval.policy_benchmark import (
    EpisodePlan,
    PolicyBenchmark,
    policy_label,
    run_policy_benchmark,
)
from dlam.eval.policy_rollout import init_policy_worker
from dlam.eval.probes import length_aware_compose, symmetric_residual
from dlam.eval.report import render_report, save_figures, write_metrics, write_outputs
from dlam.eval.spans import (
    COPY_SOURCE,
    ReconstructionSweep,
    cumulative_latents,
    direct_latents,
    reconstruction_sweep,
    relation_residuals,
    relation_sweep,
)
from dlam.eval.stats import summarize
from dlam.eval.suite import EvalResult, EvalSettings, evaluate, jsonable
from dlam.eval.tables import render_tables
from dlam.eval.variance import variance_report
from dlam.eval.windows import sprite_eval_windows

#: Exports imported on first use: ``python -m dlam.eval.demo_replay`` then runs a module the
#: package has not imported already (runpy warns otherwise).
_LAZY_EXPORTS = {
    "ReplayResult": "dlam.eval.demo_replay",
    "replay_demonstrations": "dlam.eval.demo_replay",
    "replay_episode": "dlam.eval.demo_replay",
}


def __getattr__(name: str) -> Any:
    if name in _LAZY_EXPORTS:
        return getattr(importlib.import_module(_LAZY_EXPORTS[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "COPY_SOURCE",
    "LPIPS_NOTE",
    "POLICY_BENCHMARKS",
    "UNTRAINED_PREFIX",
    "CollapseThresholds",
    "EpisodePlan",
    "EvalModel",
    "EvalResult",
    "EvalSettings",
    "LiberoBenchmark",
    "MetaWorldBenchmark",
    "PolicyBenchmark",
    "ReconstructionSweep",
    "ReplayResult",
    "WindowLatents",
    "action_probe",
    "active_dimensions",
    "change_mask",
    "collapse_verdict",
    "constant_latent_reference",
    "cumulative_latents",
    "default_name",
    "direct_latents",
    "encode_windows",
    "evaluate",
    "evaluate_libero_policy",
    "evaluate_policy",
    "fit_ridge",
    "get_policy_benchmark",
    "informativeness_report",
    "init_libero_worker",
    "init_policy_worker",
    "jsonable",
    "latent_norms",
    "length_aware_compose",
    "linear_probe",
    "load_model",
    "load_windows",
    "lpips_status",
    "make_policy_benchmark",
    "masked_psnr",
    "policy_label",
    "psnr",
    "r2_score",
    "reconstruction_sweep",
    "relation_residuals",
    "relation_sweep",
    "render_report",
    "render_tables",
    "replay_demonstrations",
    "replay_episode",
    "run_policy_benchmark",
    "save_figures",
    "settings_from_config",
    "sprite_eval_windows",
    "ssim",
    "summarize",
    "symmetric_residual",
    "unique_names",
    "variance_report",
    "window_pairs",
    "write_comparison",
    "write_metrics",
    "write_outputs",
]
