"""Span sweeps of paper §4.2: relation residuals over k…10k and reconstruction over k…5k.

Everything here is per window: the sweeps return ``[W, H]`` tensors (one column per span, spans in
segments of k frames) and :mod:`dlam.eval.stats` averages them afterwards.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import torch

from dlam.eval.latents import WindowLatents
from dlam.eval.metrics import change_mask, masked_psnr, psnr, ssim
from dlam.eval.model import EvalModel
from dlam.eval.probes import length_aware_compose, symmetric_residual
from dlam.modules.operators import CompositionOperator, compose_sequence
from dlam.modules.tokenizer import frames_to_float

__all__ = [
    "COPY_SOURCE",
    "ReconstructionSweep",
    "cumulative_latents",
    "direct_latents",
    "reconstruction_sweep",
    "relation_residuals",
    "relation_sweep",
]

#: Name of the copy-source baseline in a :class:`ReconstructionSweep`.
COPY_SOURCE = "copy_source"


def relation_residuals(
    direct: torch.Tensor,
    chain: torch.Tensor,
    backward: torch.Tensor,
    *,
    operator: CompositionOperator,
) -> dict[str, torch.Tensor]:
    """The three residuals of one span ``h``, per window.

    Args:
        direct: ``z(a → a + hk)`` ``[W, K, d]``.
        chain: the adjacent transitions ``z_1 … z_h`` ``[W, h, K, d]``.
        backward: ``z(a + hk → a)`` ``[W, K, d]``.

    Keyword Args:
        operator: the model's pairwise operator, for the own-operator composition residual.

    Returns:
        ``[W]`` tensors ``r_comp = R_sym(z_direct, C_h(z_1:h))`` (the paper's length-aware probe),
        ``r_rev = R_sym(z_direct, −z_backward)`` and ``r_comp_operator = R_sym(z_direct,
        z_1 ∘ … ∘ z_h)`` composed left to right with ``operator`` (means only).
    """
    composed, _ = compose_sequence(chain, operator=operator)
    return {
        "r_comp": symmetric_residual(direct, length_aware_compose(chain)),
        "r_rev": symmetric_residual(direct, -backward),
        "r_comp_operator": symmetric_residual(direct, composed),
    }


def relation_sweep(
    latents: WindowLatents,
    spans: list[int],
    *,
    operator: CompositionOperator,
    shuffle: torch.Tensor | None = None,
) -> dict[str, torch.Tensor]:
    """Relation residuals for every span.

    Args:
        latents: the encoded windows (means are used; z is the posterior mean or the point).
        spans: spans h in segments, each ≤ the windows' segment count.

    Keyword Args:
        operator: the model's pairwise operator.
        shuffle: optional window permutation ``[W]``; adds ``r_comp_shuffled`` and
            ``r_rev_shuffled``, the same residuals with the right-hand side taken from another
            window (what unrelated latents of the same distribution score).

    Returns:
        ``[W, H]`` tensors keyed ``r_comp``, ``r_rev``, ``r_comp_operator`` (and the shuffled ones).
    """
    columns: dict[str, list[torch.Tensor]] = {}
    for h in spans:
        direct = latents.pair(0, h)[0]
        chain = latents.chain(h)[0]
        backward = latents.pair(h, 0)[0]
        values = relation_residuals(direct, chain, backward, operator=operator)
        if shuffle is not None:
            values["r_comp_shuffled"] = symmetric_residual(
                direct, length_aware_compose(chain[shuffle])
            )
            values["r_rev_shuffled"] = symmetric_residual(direct, -backward[shuffle])
        for name, value in values.items():
            columns.setdefault(name, []).append(value)
    return {name: torch.stack(cols, 1) for name, cols in columns.items()}


def direct_latents(latents: WindowLatents, spans: list[int]) -> torch.Tensor:
    """``z(a → a + hk)`` for every span, ``[W, H, K, d]``."""
    return torch.stack([latents.pair(0, h)[0] for h in spans], 1)


def cumulative_latents(
    latents: WindowLatents,
    spans: list[int],
    *,
    operator: CompositionOperator,
    rho: float,
) -> torch.Tensor:
    """The adjacent transitions composed left to right with the model's operator, ``[W, H, K, d]``.

    Log-variances enter the normalized operator when the variant has them (they do not change the
    composed mean, which is all the decoder sees).
    """
    out = []
    for h in spans:
        loc, log_var = latents.chain(h)
        out.append(compose_sequence(loc, log_var, operator=operator, rho=rho)[0])
    return torch.stack(out, 1)


@dataclass
class ReconstructionSweep:
    """Per-window reconstruction metrics of several latent conditions (plus copy-source).

    Attributes:
        spans: the spans h (segments).
        metrics: ``{condition: {"psnr", "change_psnr"[, "ssim"]}}``, each ``[W, H]``
            (``change_psnr`` is NaN where source and target do not differ); includes
            :data:`COPY_SOURCE`.
        examples: ``{condition: [E, H, C, H, W]}`` predictions of the first E windows, plus
            ``"source"`` ``[E, C, H, W]`` and ``"target"`` ``[E, H, C, H, W]`` (float in [0, 1]).
    """

    spans: list[int]
    metrics: dict[str, dict[str, torch.Tensor]]
    examples: dict[str, torch.Tensor] = field(default_factory=dict)


def _score(
    pred: torch.Tensor, target: torch.Tensor, mask: torch.Tensor, *, with_ssim: bool
) -> dict[str, torch.Tensor]:
    """Metrics of ``[b, H, C, H, W]`` predictions, each ``[b, H]``."""
    b, h = target.shape[:2]
    pred, target, mask = pred.flatten(0, 1), target.flatten(0, 1), mask.flatten(0, 1)
    out = {
        "psnr": psnr(pred, target).view(b, h),
        "change_psnr": masked_psnr(pred, target, mask).view(b, h),
    }
    if with_ssim:
        out["ssim"] = ssim(pred, target).view(b, h)
    return out


@torch.no_grad()
def reconstruction_sweep(
    model: EvalModel,
    pixels: torch.Tensor,
    conditions: dict[str, torch.Tensor],
    spans: list[int],
    *,
    batch_size: int = 32,
    change_threshold: float = 0.1,
    num_examples: int = 0,
    ssim_for: set[str] | None = None,
) -> ReconstructionSweep:
    """Decode ``O_{a+hk}`` from ``O_a`` under each latent condition and score it per window.

    Args:
        model: the model under evaluation (its decoder is used).
        pixels: uint8 or float ``[W, n + 1, C, H, W]``.
        conditions: ``{name: loc}`` with loc ``[W, H, K, d]`` (one latent per span) or
            ``[W, 1, K, d]`` (one latent for all spans, decoded once, e.g. z = 0).
        spans: the spans h (segments), ``H`` of them.

    Keyword Args:
        batch_size: windows per decoder call. Defaults to 32.
        change_threshold: per-pixel threshold of the change region (see
            :func:`~dlam.eval.metrics.change_mask`). Defaults to 0.1.
        num_examples: keep the predictions of this many leading windows. Defaults to 0.
        ssim_for: the conditions (and/or :data:`COPY_SOURCE`) that also get SSIM; ``None``
            scores all of them (SSIM is the costly metric).

    Returns:
        A :class:`ReconstructionSweep`; the copy-source baseline is always included.
    """
    if COPY_SOURCE in conditions:
        raise ValueError(f"{COPY_SOURCE!r} is reserved for the copy-source baseline")
    for name, loc in conditions.items():
        if loc.ndim != 4 or loc.shape[0] != pixels.shape[0] or loc.shape[1] not in (1, len(spans)):
            raise ValueError(
                f"condition {name!r} has shape {tuple(loc.shape)}; expected "
                f"[{pixels.shape[0]}, {len(spans)} or 1, K, d]"
            )
    device = model.device
    columns: dict[str, dict[str, list[torch.Tensor]]] = {}
    examples: dict[str, list[torch.Tensor]] = {}
    for start in range(0, pixels.shape[0], batch_size):
        stop = min(start + batch_size, pixels.shape[0])
        frames = frames_to_float(pixels[start:stop].to(device)).float()
        source, target = frames[:, 0], frames[:, spans]
        b, h = target.shape[:2]
        mask = change_mask(
            source[:, None].expand_as(target).flatten(0, 1),
            target.flatten(0, 1),
            threshold=change_threshold,
        ).view(b, h, 1, *target.shape[-2:])
        preds = {COPY_SOURCE: source[:, None].expand_as(target)}
        for name, loc in conditions.items():
            loc = loc[start:stop].to(device)
            width = loc.shape[1]
            with model.network_context(device):
                out = model.decoder(
                    source[:, None].expand(-1, width, -1, -1, -1).flatten(0, 1), loc.flatten(0, 1)
                )
            preds[name] = out.float().view(b, width, *source.shape[1:]).expand_as(target)
        for name, pred in preds.items():
            with_ssim = ssim_for is None or name in ssim_for
            for metric, value in _score(pred, target, mask, with_ssim=with_ssim).items():
                columns.setdefault(name, {}).setdefault(metric, []).append(value.cpu())
        keep = max(0, min(num_examples - start, b))
        if keep:
            examples.setdefault("source", []).append(source[:keep].cpu())
            examples.setdefault("target", []).append(target[:keep].cpu())
            for name, pred in preds.items():
                examples.setdefault(name, []).append(pred[:keep].clamp(0, 1).cpu())
    metrics = {
        name: {metric: torch.cat(parts) for metric, parts in by_metric.items()}
        for name, by_metric in columns.items()
    }
    return ReconstructionSweep(
        list(spans), metrics, {name: torch.cat(parts) for name, parts in examples.items()}
    )
