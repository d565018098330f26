"""The full transition-representation evaluation of one model on one set of windows (paper §4.2
plus the informativeness, action-probe and variance diagnostics), as one ``metrics.json`` dict."""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass, field
from typing import Any

import torch
from tensordict import TensorDictBase

from dlam.data.synthetic import TRUE_UNCERTAINTY_KEY
from dlam.eval.action_probe import action_probe
from dlam.eval.informativeness import CollapseThresholds, informativeness_report
from dlam.eval.latents import WindowLatents, encode_windows
from dlam.eval.metrics import lpips_status
from dlam.eval.model import EvalModel
from dlam.eval.spans import (
    COPY_SOURCE,
    ReconstructionSweep,
    cumulative_latents,
    direct_latents,
    reconstruction_sweep,
    relation_sweep,
)
from dlam.eval.stats import band_mean, summarize
from dlam.eval.variance import variance_report
from dlam.keys import EPISODE_KEY, PIXELS_KEY

__all__ = [
    "DEFAULT_BANDS",
    "METRICS_SCHEMA_VERSION",
    "EvalResult",
    "EvalSettings",
    "evaluate",
    "jsonable",
]

METRICS_SCHEMA_VERSION = 1
#: Span bands (inclusive, in segments): the supervised k–2k, the paper's 3k–5k, the far 6k–10k.
DEFAULT_BANDS: dict[str, tuple[int, int]] = {"1k-2k": (1, 2), "3k-5k": (3, 5), "6k-10k": (6, 10)}


@dataclass
class EvalSettings:
    """What :func:`evaluate` measures.

    Attributes:
        relation_spans: relation residuals over spans 1…this (segments; paper: 10).
        reconstruction_spans: reconstruction over spans 1…this (paper: 5).
        batch_size: windows per encoder / decoder call.
        change_threshold: per-pixel |target − source| threshold of the change region.
        num_examples: windows whose reconstructions are kept for the strip plot.
        probe_ridge: λ of the action probe; ``None`` cross-validates it over fit episodes.
        probe_train_fraction: share of episodes the probe is fit on.
        seed: seed of the window shuffle (shuffled-z references) and the probe split.
        bands: named inclusive span bands averaged in ``metrics["bands"]``.
        thresholds: collapse limits.
    """

    relation_spans: int = 10
    reconstruction_spans: int = 5
    batch_size: int = 32
    change_threshold: float = 0.1
    num_examples: int = 4
    probe_ridge: float | None = None
    probe_train_fraction: float = 0.5
    seed: int = 0
    bands: dict[str, tuple[int, int]] = field(default_factory=lambda: dict(DEFAULT_BANDS))
    thresholds: CollapseThresholds = field(default_factory=CollapseThresholds)

    @property
    def num_segments(self) -> int:
        return max(self.relation_spans, self.reconstruction_spans)

    def to_dict(self) -> dict[str, Any]:
        out = asdict(self)
        out["bands"] = {k: list(v) for k, v in self.bands.items()}
        return out


@dataclass
class EvalResult:
    """What :func:`evaluate` returns.

    Attributes:
        metrics: the JSON-ready ``metrics.json`` dict (schema in :func:`evaluate`).
        latents: the encoded windows (for the PCA plot).
        sweep: the reconstruction sweep with example predictions (for the strip plot).
    """

    metrics: dict[str, Any]
    latents: WindowLatents
    sweep: ReconstructionSweep


def _derangement(episodes: torch.Tensor, seed: int) -> torch.Tensor:
    """A window permutation with no fixed point; windows of other episodes are preferred."""
    n = episodes.numel()
    if n < 2:
        raise ValueError("the shuffled-z references need at least 2 windows")
    gen = torch.Generator().manual_seed(seed)
    order = torch.randperm(n, generator=gen)
    # Sort by episode inside the random order, then shift by half: partners mostly differ.
    order = order[torch.sort(episodes[order], stable=True).indices]
    out = torch.empty(n, dtype=torch.long)
    out[order] = order.roll(n // 2)
    return out


def _reconstruction_entry(sweep: ReconstructionSweep) -> dict[str, Any]:
    m = sweep.metrics
    out: dict[str, Any] = {
        name: {metric: summarize(value) for metric, value in m[name].items()}
        for name in ("direct", "cumulative", COPY_SOURCE)
    }
    out["gain_over_copy_source"] = {
        name: {
            metric: summarize(m[name][metric] - m[COPY_SOURCE][metric])
            for metric in ("psnr", "ssim", "change_psnr")
        }
        for name in ("direct", "cumulative")
    }
    out["lpips"] = lpips_status()
    return out


def _bands(metrics: dict[str, Any], bands: dict[str, tuple[int, int]]) -> dict[str, Any]:
    rel_spans = metrics["spans"]["relation"]
    rec_spans = metrics["spans"]["reconstruction"]
    rel, rec = metrics["relations"], metrics["reconstruction"]
    out = {}
    for label, band in bands.items():
        entry = {
            name: band_mean(rel[name]["mean"], rel_spans, band)
            for name in ("r_comp", "r_rev", "r_comp_operator")
        }
        for path in ("direct", "cumulative", COPY_SOURCE):
            for metric in ("psnr", "ssim", "change_psnr"):
                entry[f"{path}_{metric}"] = band_mean(rec[path][metric]["mean"], rec_spans, band)
        for path in ("direct", "cumulative"):
            gain = rec["gain_over_copy_source"][path]
            for metric in ("psnr", "ssim"):
                entry[f"{path}_gain_{metric}"] = band_mean(gain[metric]["mean"], rec_spans, band)
        entry["lpips"] = rec["lpips"]
        out[label] = entry
    return out


def evaluate(
    model: EvalModel,
    windows: TensorDictBase,
    settings: EvalSettings | None = None,
    *,
    data_info: dict[str, Any] | None = None,
) -> EvalResult:
    """Evaluate one model's transition representation on held-out windows.

    Args:
        model: the model under evaluation.
        windows: TensorDict ``[W]`` with ``pixels`` ``[W, n + 1, C, H, W]`` (frames
            ``a, a + k, …, a + nk``), ``episode`` ``[W]`` and optionally ``action_sum`` or
            ``displacement`` ``[W, n, A]`` for the probe.
        settings: what to measure; defaults to :class:`EvalSettings`.

    Keyword Args:
        data_info: provenance copied into ``metrics["data"]`` (path, camera, gap, seed).

    Returns:
        :class:`EvalResult`. ``metrics`` keys: ``schema_version``, ``model``, ``data``,
        ``settings``, ``spans`` (``relation``/``reconstruction`` in segments, ``*_frames`` in
        frames when the gap is known), ``relations`` (``r_comp``, ``r_rev``, ``r_comp_operator``,
        ``r_comp_shuffled``, ``r_rev_shuffled``: per-span ``mean``/``std``/``stderr``/``count``),
        ``reconstruction`` (``direct``, ``cumulative``, ``copy_source`` × ``psnr``/``ssim``/
        ``change_psnr``; ``gain_over_copy_source``; ``lpips`` note), ``bands``,
        ``informativeness``, ``action_probe``, ``variance``, ``seconds``.
    """
    settings = settings or EvalSettings()
    started = time.perf_counter()
    pixels = windows.get(PIXELS_KEY)
    n = pixels.shape[1] - 1
    if n < settings.num_segments:
        raise ValueError(
            f"windows hold {n} segments; the settings need {settings.num_segments} "
            f"(relation_spans={settings.relation_spans}, "
            f"reconstruction_spans={settings.reconstruction_spans})"
        )
    episodes = (
        windows.get(EPISODE_KEY) if EPISODE_KEY in windows.keys() else torch.arange(pixels.shape[0])
    )
    rel_spans = list(range(1, settings.relation_spans + 1))
    rec_spans = list(range(1, settings.reconstruction_spans + 1))
    operator = model.variant.operator
    shuffle = _derangement(episodes, settings.seed)

    with torch.no_grad():
        latents = encode_windows(
            model, pixels[:, : settings.num_segments + 1], batch_size=settings.batch_size
        )
        relations = relation_sweep(latents, rel_spans, operator=operator, shuffle=shuffle)
        direct = direct_latents(latents, rec_spans)
        conditions = {
            "direct": direct,
            "cumulative": cumulative_latents(latents, rec_spans, operator=operator, rho=model.rho),
            "zero": torch.zeros_like(direct[:, :1]),
            "shuffled": direct[shuffle],
        }
        sweep = reconstruction_sweep(
            model,
            pixels,
            conditions,
            rec_spans,
            batch_size=settings.batch_size,
            change_threshold=settings.change_threshold,
            num_examples=settings.num_examples,
            ssim_for={"direct", "cumulative", COPY_SOURCE},
        )

    data = dict(data_info or {})
    data.setdefault("num_windows", int(pixels.shape[0]))
    data.setdefault("num_episodes", int(episodes.unique().numel()))
    data.setdefault("image_size", list(pixels.shape[-2:]))
    gap = data.get("gap")
    spans: dict[str, Any] = {"relation": rel_spans, "reconstruction": rec_spans}
    if gap is not None:
        spans["relation_frames"] = [h * int(gap) for h in rel_spans]
        spans["reconstruction_frames"] = [h * int(gap) for h in rec_spans]
    metrics: dict[str, Any] = {
        "schema_version": METRICS_SCHEMA_VERSION,
        "model": model.describe(),
        "data": data,
        "settings": settings.to_dict(),
        "spans": spans,
        "relations": {name: summarize(value) for name, value in relations.items()},
        "reconstruction": _reconstruction_entry(sweep),
    }
    metrics["bands"] = _bands(metrics, settings.bands)
    metrics["informativeness"] = informativeness_report(
        sweep,
        latents,
        relations,
        rel_spans,
        operator=operator,
        distributional=model.variant.distributional,
        thresholds=settings.thresholds,
    )
    metrics["action_probe"] = action_probe(
        latents,
        windows,
        ridge=settings.probe_ridge,
        train_fraction=settings.probe_train_fraction,
        seed=settings.seed,
    )
    metrics["variance"] = variance_report(
        latents,
        variant=model.variant,
        rho=model.rho,
        bounds=model.log_var_bounds,
        spans=[h for h in rel_spans if h >= 2],
        true_uncertainty=windows.get(TRUE_UNCERTAINTY_KEY, None),
        displacement=windows.get("displacement", None),
    )
    metrics["seconds"] = time.perf_counter() - started
    return EvalResult(metrics, latents, sweep)


def jsonable(value: Any) -> Any:
    """``value`` with NaN / inf floats replaced by ``None`` (strict JSON), recursively."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [jsonable(v) for v in value]
    return value
