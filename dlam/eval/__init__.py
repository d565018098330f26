"""Evaluation: metrics, relation probes, span sweeps, informativeness, probes, plots, reports."""

from dlam.eval.action_probe import action_probe, fit_ridge, linear_probe, r2_score
from dlam.eval.informativeness import (
    CollapseThresholds,
    active_dimensions,
    collapse_verdict,
    constant_latent_reference,
    informativeness_report,
    latent_norms,
)
from dlam.eval.latents import WindowLatents, encode_windows, window_pairs
from dlam.eval.metrics import LPIPS_NOTE, change_mask, lpips_status, masked_psnr, psnr, ssim
from dlam.eval.model import EvalModel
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

__all__ = [
    "COPY_SOURCE",
    "LPIPS_NOTE",
    "CollapseThresholds",
    "EvalModel",
    "EvalResult",
    "EvalSettings",
    "ReconstructionSweep",
    "WindowLatents",
    "action_probe",
    "active_dimensions",
    "change_mask",
    "collapse_verdict",
    "constant_latent_reference",
    "cumulative_latents",
    "direct_latents",
    "encode_windows",
    "evaluate",
    "fit_ridge",
    "informativeness_report",
    "jsonable",
    "latent_norms",
    "length_aware_compose",
    "linear_probe",
    "lpips_status",
    "masked_psnr",
    "psnr",
    "r2_score",
    "reconstruction_sweep",
    "relation_residuals",
    "relation_sweep",
    "render_report",
    "render_tables",
    "save_figures",
    "sprite_eval_windows",
    "ssim",
    "summarize",
    "symmetric_residual",
    "variance_report",
    "window_pairs",
    "write_metrics",
    "write_outputs",
]
