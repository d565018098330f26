"""Precompute the latent targets of policy training once, with a frozen pretrained encoder.

Examples::

    # labels every camera of the dataset into data/mw.latents (next to the dataset)
    python -m dlam.recipes.label checkpoint=runs/pretrain/dlam-seed0 data_path=data/mw
    # one view, elsewhere, bigger encoder batches
    python -m dlam.recipes.label checkpoint=runs/pretrain/dlam-seed0 data_path=data/mw \\
        views=[corner2] out_path=data/mw.dlam-latents batch_size=256

Row ``T`` of a view's labels is ``μ(I_T → I_{T+1})`` (posterior mean, float32 ``[K, d]``); the
last frame of every episode has no pair and is marked invalid. See
:mod:`dlam.data.policy_dataset` for the layout and for how training reads it.
"""

from __future__ import annotations

import os
import shutil
from collections.abc import Sequence
from pathlib import Path

import hydra
import torch
from omegaconf import DictConfig
from tqdm.auto import tqdm

from dlam.data import EpisodeDataset
from dlam.data.policy_dataset import LatentLabels, default_labels_path
from dlam.modules.tokenizer import frames_to_float
from dlam.precision import resolve_precision
from dlam.recipes import CONFIG_PATH
from dlam.training import load_pretrained

__all__ = ["CONFIG_PATH", "label_dataset", "main"]


@torch.no_grad()
def label_dataset(
    checkpoint: str | os.PathLike,
    data_path: str | os.PathLike,
    *,
    out_path: str | os.PathLike | None = None,
    views: Sequence[str] | None = None,
    batch_size: int = 64,
    device: str = "cpu",
    precision: str = "auto",
    overwrite: bool = False,
    progress: bool = True,
) -> LatentLabels:
    """Encode every consecutive frame pair of a dataset and write the means next to it.

    Args:
        checkpoint: a pretraining checkpoint (anything :func:`~dlam.training.load_pretrained`
            takes).
        data_path: the episode dataset.

    Keyword Args:
        out_path: the label directory. Defaults to ``<data_path>.latents``.
        views: cameras to label. Defaults to every camera of the dataset.
        batch_size: pairs per encoder call.
        device: where the encoder runs.
        precision: of the encoder passes (``"auto"``, ``"bf16"``, ``"fp32"``; see
            :mod:`dlam.precision`); the labels are stored in float32 either way.
        overwrite: replace existing labels (otherwise they are refused).
        progress: show a tqdm bar.

    Returns:
        The written :class:`~dlam.data.policy_dataset.LatentLabels`.

    Raises:
        FileExistsError: labels exist at ``out_path`` and ``overwrite`` is False.
        ValueError: the dataset's resolution differs from the encoder's image size.
    """
    dataset = EpisodeDataset.load(data_path)
    out = Path(out_path) if out_path is not None else default_labels_path(dataset.path)
    if out.exists():
        if not overwrite:
            raise FileExistsError(f"{out} already exists; pass overwrite=true to replace it")
        shutil.rmtree(out)
    pretrained = load_pretrained(checkpoint, device=device)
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
    for record in dataset.episodes:
        valid[record.start : record.stop - 1] = True
    rows = valid.nonzero().squeeze(-1)
    k, d = pretrained.model_config.num_latents, pretrained.model_config.latent_dim
    latents = {}
    bar = tqdm(total=len(views) * rows.numel(), unit="pair", disable=not progress, desc="label")
    for view in views:
        frames = dataset.frames(view)
        z = torch.zeros(n, k, d)
        for start in range(0, rows.numel(), batch_size):
            t = rows[start : start + batch_size]
            source = frames_to_float(frames[t]).to(device)
            target = frames_to_float(frames[t + 1]).to(device)
            with resolved.autocast():
                loc = pretrained.encoder(source, target)[0]
            z[t] = loc.float().cpu()
            bar.update(t.numel())
        latents[view] = z
    bar.close()
    meta = {
        "dataset": str(dataset.path),
        "encoder": {
            "path": str(pretrained.path),
            "variant": pretrained.variant,
            "step": pretrained.step,
        },
        "precision": resolved.describe(),
    }
    return LatentLabels.write(out, latents, valid, meta=meta)


@hydra.main(config_path=CONFIG_PATH, config_name="label", version_base=None)
def main(cfg: DictConfig) -> None:
    """Entry point of ``python -m dlam.recipes.label`` (configs/label.yaml); prints the label
    directory."""
    if cfg.num_threads:
        torch.set_num_threads(cfg.num_threads)
    labels = label_dataset(
        cfg.checkpoint,
        cfg.data_path,
        out_path=cfg.out_path,
        views=None if cfg.views is None else list(cfg.views),
        batch_size=cfg.batch_size,
        device=cfg.device,
        precision=cfg.precision,
        overwrite=cfg.overwrite,
        progress=cfg.progress,
    )
    print(labels.path)


if __name__ == "__main__":
    main()
