"""Precompute the latent targets of policy training once, with a frozen pretrained encoder.

Examples::

    # labels every camera of the dataset into data/mw.latents (next to the dataset)
    python -m dlam.recipes.label checkpoint=runs/pretrain/dlam-seed0 data_path=data/mw
    # one view, elsewhere, bigger encoder batches
    python -m dlam.recipes.label checkpoint=runs/pretrain/dlam-seed0 data_path=data/mw \\
        views=[corner2] labels_path=data/mw.dlam-latents batch_size=256
    # the encoders' training gap instead of the paper's consecutive frames (a recorded departure)
    python -m dlam.recipes.label checkpoint=runs/pretrain/dlam-seed0 data_path=data/mw gap=10

Row ``T`` of a view's labels is ``μ(I_T → I_{T+gap})`` (posterior mean, float32 ``[K, d]``; the
paper's Eq. 14 is gap 1), the target frame clamped to the episode's last frame; the last frame of
every episode has no pair and is marked invalid. Labelling also writes each view's latent
statistics (``stats.safetensors``, on the training split: the policy's normalisation) and measures
the encoder's informativeness on a seeded subset of full-gap pairs (decoder PSNR with the true z
against z = 0 and another pair's z, :func:`dlam.eval.labelling.label_informativeness`) and
how much of the summed action between each pair's frames its label predicts (a ridge probe on
held-out episodes, beside pixel controls: :mod:`dlam.eval.label_probe`), both recorded in
``labels.json`` and printed. See :mod:`dlam.data.policy_dataset` for the layout and
for how training reads it.
"""

from __future__ import annotations

import hydra
import torch
from omegaconf import DictConfig

from dlam.eval.labelling import informativeness_lines, label_dataset
from dlam.recipes import CONFIG_PATH

__all__ = ["CONFIG_PATH", "label_dataset", "main"]


@hydra.main(config_path=CONFIG_PATH, config_name="label", version_base=None)
def main(cfg: DictConfig) -> None:
    """Entry point of ``python -m dlam.recipes.label`` (configs/label.yaml); prints the
    informativeness of each view and the label directory."""
    if cfg.num_threads:
        torch.set_num_threads(cfg.num_threads)
    labels = label_dataset(
        cfg.checkpoint,
        cfg.data_path,
        labels_path=cfg.labels_path,
        views=None if cfg.views is None else list(cfg.views),
        gap=cfg.gap,
        informativeness_pairs=cfg.informativeness.num_pairs,
        seed=cfg.informativeness.seed,
        batch_size=cfg.batch_size,
        device=cfg.device,
        precision=cfg.precision,
        overwrite=cfg.overwrite,
        progress=cfg.progress,
    )
    for line in informativeness_lines(labels.meta):
        print(line)
    print(labels.path)


if __name__ == "__main__":
    main()
