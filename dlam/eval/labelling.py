"""Latent labels of policy training, and whether they carry anything at the gap they label.

:func:`label_dataset` encodes every pair ``(I_T, I_{T+gap})`` of a dataset with a frozen
pretrained encoder and writes the means, their statistics and the informativeness next to the
dataset (:class:`~dlam.data.policy_dataset.LatentLabels`; ``python -m dlam.recipes.label``).
:func:`label_informativeness` decodes a fixed, seeded subset of the labelled pairs
``(I_T, I_{T+gap})`` with the true z, with z = 0 and with z of another pair, and reports the PSNR
gaps — the informativeness diagnostics of the evaluation (:func:`~dlam.eval.evaluate` on
one-segment windows, its ``"informativeness"`` entry), measured on the label's own pairs.
"""

from __future__ import annotations

import logging
import os
import shutil
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import torch
from tensordict import TensorDict
from tqdm.auto import tqdm

from dlam.data import EpisodeDataset
from dlam.data.policy_dataset import LatentLabels, default_labels_path
from dlam.eval.label_probe import (
    action_probe_lines,
    full_gap_rows,
    labels_action_probe,
    pooled_frames,
)
from dlam.eval.model import EvalModel
from dlam.eval.spans import COPY_SOURCE
from dlam.eval.suite import EvalSettings, evaluate
from dlam.keys import EPISODE_KEY, PIXELS_KEY
from dlam.modules.normalization import compute_feature_stats, latent_feature
from dlam.modules.tokenizer import frames_to_float
from dlam.precision import Precision, resolve_precision
from dlam.training.pretrained import load_pretrained

__all__ = [
    "full_gap_pairs",
    "informativeness_lines",
    "label_dataset",
    "label_informativeness",
    "pair_windows",
]

logger = logging.getLogger(__name__)


def full_gap_pairs(
    episodes: Sequence[Any], gap: int, num_pairs: int, *, seed: int = 0
) -> tuple[torch.Tensor, torch.Tensor]:
    """A seeded subset of the full-gap pairs ``(T, T + gap)`` inside the episodes.

    Args:
        episodes: episode records with ``start``, ``stop`` (exclusive) and ``id``.
        gap: frames between source and target (≥ 1).
        num_pairs: how many pairs to draw (all of them when fewer exist).

    Keyword Args:
        seed: seed of the draw.

    Returns:
        ``(rows, episode ids)``, int64 ``[W]`` each: source frame rows (sorted) and their episodes.
    """
    rows_all, ids_all = full_gap_rows(episodes, gap)
    generator = torch.Generator().manual_seed(seed)
    pick = torch.randperm(rows_all.numel(), generator=generator)[:num_pairs].sort().values
    return rows_all[pick], ids_all[pick]


def pair_windows(frames: torch.Tensor, rows: torch.Tensor, gap: int) -> torch.Tensor:
    """One-segment windows ``[W, 2, C, H, W]``: frames ``rows`` and ``rows + gap`` of ``frames``
    ``[N, C, H, W]``."""
    return torch.stack([frames[rows], frames[rows + gap]], 1)


def label_informativeness(
    model: EvalModel,
    pixels: torch.Tensor,
    episodes: torch.Tensor,
    *,
    seed: int = 0,
    batch_size: int = 32,
) -> dict[str, Any]:
    """PSNR of the decoder with the true z, with z = 0 and with another pair's z on given pairs.

    Args:
        model: the pretrained model (its encoder labels, its decoder decodes).
        pixels: uint8 or float ``[W, 2, C, H, W]`` (:func:`pair_windows`), ``W ≥ 2``.
        episodes: int64 ``[W]``: the episode of each pair (another pair's z is preferably taken
            from another episode).

    Keyword Args:
        seed: seed of the pair shuffle (the other-pair z).
        batch_size: pairs per encoder / decoder call.

    Returns:
        ``num_pairs``, ``psnr_true_z``, ``psnr_zero_z``, ``psnr_shuffled_z``,
        ``psnr_copy_source`` (dB, means over pairs), ``gap_zero_db`` (true − zero),
        ``gap_shuffled_db`` (true − shuffled), ``collapsed`` and ``verdict`` (the evaluation's
        :func:`~dlam.eval.informativeness.collapse_verdict`).
    """
    windows = TensorDict({PIXELS_KEY: pixels, EPISODE_KEY: episodes}, batch_size=[pixels.shape[0]])
    settings = EvalSettings(
        relation_spans=1,
        reconstruction_spans=1,
        batch_size=batch_size,
        num_examples=0,
        seed=seed,
        bands={},
    )
    result = evaluate(model, windows, settings)
    info = result.metrics["informativeness"]
    copy_source = result.metrics["reconstruction"][COPY_SOURCE]["psnr"]["mean"][0]
    return {
        "num_pairs": int(pixels.shape[0]),
        "psnr_true_z": info["psnr_true_z"]["mean"][0],
        "psnr_zero_z": info["psnr_zero_z"]["mean"][0],
        "psnr_shuffled_z": info["psnr_shuffled_z"]["mean"][0],
        "psnr_copy_source": copy_source,
        "gap_zero_db": info["gap_zero_db_mean"],
        "gap_shuffled_db": info["gap_shuffled_db_mean"],
        "collapsed": info["collapsed"],
        "verdict": info["verdict"],
    }


@torch.no_grad()
def label_dataset(
    checkpoint: str | os.PathLike,
    data_path: str | os.PathLike,
    *,
    labels_path: str | os.PathLike | None = None,
    views: Sequence[str] | None = None,
    gap: int = 1,
    informativeness_pairs: int = 256,
    seed: int = 0,
    batch_size: int = 64,
    device: str = "cpu",
    precision: str = "auto",
    overwrite: bool = False,
    progress: bool = True,
) -> LatentLabels:
    """Encode every frame pair ``(T, T + gap)`` of a dataset and write the means next to it.

    Args:
        checkpoint: a pretraining checkpoint (anything :func:`~dlam.training.load_pretrained`
            takes).
        data_path: the episode dataset.

    Keyword Args:
        labels_path: the label directory. Defaults to ``<data_path>.latents``.
        views: cameras to label. Defaults to every camera of the dataset.
        gap: frames from source to target (1: the paper's Eq. 14; any other value is recorded
            under ``departures``). Targets past an episode's end are its last frame.
        informativeness_pairs: full-gap pairs (a seeded subset, the same for every view)
            on which the informativeness is measured; 0 skips it.
        seed: seed of that subset and of its other-pair shuffle.
        batch_size: pairs per encoder call.
        device: where the encoder runs.
        precision: of the encoder passes (``"auto"``, ``"bf16"``, ``"fp32"``; see
            :mod:`dlam.precision`); the labels are stored in float32 either way.
        overwrite: replace existing labels (otherwise they are refused).
        progress: show a tqdm bar.

    Returns:
        The written :class:`~dlam.data.policy_dataset.LatentLabels`. Besides the dataset,
        the encoder (``path``, ``variant``, ``step``, ``sha256``: its weights' digest) and
        precision, ``labels.json`` holds ``gap``; ``departures`` (list of str, empty
        at gap 1); ``informativeness``: ``gap``, ``requested_pairs``, ``seed``, ``status``
        (``"ok"`` / ``"skipped"``, with a ``note``) and ``views``: ``{view:``
        :func:`label_informativeness` ``}``; ``stats``: ``file``, ``rows``, ``count`` and
        ``rms_per_element`` per view (the values: ``stats.safetensors``, ``latent/<view>``).

    Raises:
        FileExistsError: labels exist at ``labels_path`` and ``overwrite`` is False.
        ValueError: the dataset's resolution differs from the encoder's image size, or
            ``gap < 1``.
    """
    if gap < 1:
        raise ValueError(f"gap must be >= 1, got {gap}")
    dataset = EpisodeDataset.load(data_path)
    out = Path(labels_path) if labels_path is not None else default_labels_path(dataset.path)
    if out.exists():
        if not overwrite:
            raise FileExistsError(f"{out} already exists; pass overwrite=true to replace it")
        shutil.rmtree(out)
    pretrained = load_pretrained(checkpoint, device=device)
    planned = (pretrained.config.get("trainer") or {}).get("steps")
    if isinstance(planned, int) and pretrained.step < planned:
        logger.warning(
            "labelling with %s at step %d of its run's %d: the encoder has not finished "
            "training (point checkpoint at a finished run, or at the step meant)",
            pretrained.path,
            pretrained.step,
            planned,
        )
    resolved = resolve_precision(precision, device)
    size = pretrained.model_config.image_size
    if tuple(dataset.resolution) != (size, size):
        raise ValueError(
            f"dataset {dataset.path} has resolution {list(dataset.resolution)}; the encoder of "
            f"{pretrained.path} was trained on {size}x{size} frames"
        )
    views = list(views) if views is not None else list(dataset.cameras)
    n = dataset.num_frames
    valid = torch.zeros(n, dtype=torch.bool)
    last = torch.zeros(n, dtype=torch.long)
    train = torch.zeros(n, dtype=torch.bool)
    for record in dataset.episodes:
        valid[record.start : record.stop - 1] = True
        last[record.start : record.stop] = record.stop - 1
        train[record.start : record.stop] = record.split == "train"
    rows = valid.nonzero().squeeze(-1)
    targets = torch.minimum(rows + gap, last[rows])
    stat_rows = valid & train if (valid & train).any() else valid
    k, d = pretrained.model_config.num_latents, pretrained.model_config.latent_dim
    latents, pooled = {}, {}
    bar = tqdm(total=len(views) * rows.numel(), unit="pair", disable=not progress, desc="label")
    for view in views:
        frames = dataset.frames(view)
        pooled[view] = pooled_frames(frames)  # the action probe's controls, from this one read
        z = torch.zeros(n, k, d)
        for start in range(0, rows.numel(), batch_size):
            t = rows[start : start + batch_size]
            source = frames_to_float(frames[t]).to(device)
            target = frames_to_float(frames[targets[start : start + batch_size]]).to(device)
            with resolved.autocast():
                loc = pretrained.encoder(source, target)[0]
            z[t] = loc.float().cpu()
            bar.update(t.numel())
        latents[view] = z
    bar.close()
    stats = {latent_feature(v): compute_feature_stats(z[stat_rows]) for v, z in latents.items()}
    informativeness = _informativeness(
        pretrained, resolved, dataset, views, gap, informativeness_pairs, seed, batch_size
    )
    meta = {
        "dataset": str(dataset.path),
        "encoder": {
            "path": str(pretrained.path),
            "variant": pretrained.variant,
            "step": pretrained.step,
            "sha256": pretrained.weights_digest,
        },
        "precision": resolved.describe(),
        "gap": gap,
        "departures": []
        if gap == 1
        else [
            f"gap={gap}: labels pair frames {gap} apart; the paper's Eq. 14 pairs consecutive "
            "frames (gap 1)"
        ],
        "informativeness": informativeness,
        "action_probe": labels_action_probe(
            latents,
            dataset.actions,
            dataset.episodes,
            gap,
            pooled=pooled,
            seed=seed,
        ),
        "stats": {
            "file": "stats.safetensors",
            "rows": "valid rows of the train split" if (valid & train).any() else "valid rows",
            "count": int(stat_rows.sum()),
            "rms_per_element": {
                v: float(z[stat_rows].pow(2).mean().sqrt()) for v, z in latents.items()
            },
        },
    }
    return LatentLabels.write(out, latents, valid, meta=meta, stats=stats)


def _informativeness(
    pretrained: Any,
    precision: Precision,
    dataset: EpisodeDataset,
    views: Sequence[str],
    gap: int,
    num_pairs: int,
    seed: int,
    batch_size: int,
) -> dict[str, Any]:
    """``labels.json["informativeness"]``: settings plus one
    :func:`label_informativeness` entry per view."""
    out: dict[str, Any] = {"gap": gap, "requested_pairs": num_pairs, "seed": seed}
    rows, episodes = full_gap_pairs(dataset.episodes, gap, num_pairs, seed=seed)
    if num_pairs == 0 or rows.numel() < 2:
        out["status"] = "skipped"
        out["note"] = f"{rows.numel()} full-gap pairs drawn; the measurement needs at least 2"
        return out
    out["status"] = "ok"
    model = EvalModel.from_pretrained(pretrained, precision=precision)
    out["views"] = {
        view: label_informativeness(
            model,
            pair_windows(dataset.frames(view), rows, gap),
            episodes,
            seed=seed,
            batch_size=batch_size,
        )
        for view in views
    }
    return out


def informativeness_lines(meta: dict[str, Any]) -> list[str]:
    """One printed line per view of ``labels.json["informativeness"]``, then the action
    probe's (:func:`~dlam.eval.label_probe.action_probe_lines`)."""
    info = meta.get("informativeness", {})
    probe = action_probe_lines(meta)
    if info.get("status") != "ok":
        note = f"({info.get('note', '')})"
        return [f"informativeness: {info.get('status', 'not measured')} {note}", *probe]
    decodes = [
        f"{view} (gap {info['gap']}, {v['num_pairs']} pairs): PSNR true z "
        f"{v['psnr_true_z']:.2f} dB, z=0 {v['psnr_zero_z']:.2f} dB "
        f"(gap {v['gap_zero_db']:+.2f} dB), other pair's z "
        f"{v['psnr_shuffled_z']:.2f} dB (gap {v['gap_shuffled_db']:+.2f} dB), copy-source "
        f"{v['psnr_copy_source']:.2f} dB" + (" — COLLAPSED" if v["collapsed"] else "")
        for view, v in info["views"].items()
    ]
    return decodes + probe
