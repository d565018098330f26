"""Evaluate a pretrained transition model on held-out windows.

Examples::

    python -m dlam.recipes.evaluate checkpoint=runs/pretrain/dlam-seed0 data_path=data/mt50 \
        camera=corner2 output_dir=eval/dlam
    python -m dlam.recipes.evaluate checkpoint=runs/pretrain/dlam-seed0 synthetic=true
    python -m dlam.recipes.evaluate checkpoint=untrained:dlam synthetic=true \
        untrained.model.image_size=32 num_windows=16      # smoke run with random weights

Writes ``<output_dir>/metrics.json``, ``report.md`` and the PNG figures (see
:mod:`dlam.eval.report`); what it reads comes from :mod:`dlam.eval.loading`.
"""

from __future__ import annotations

from typing import Any

import hydra
import torch
from omegaconf import DictConfig

from dlam.configs.presets import with_preset
from dlam.eval import evaluate, load_model, load_windows, settings_from_config, write_outputs
from dlam.precision import resolve_precision
from dlam.recipes import CONFIG_PATH

__all__ = ["main", "run"]


def run(cfg: DictConfig) -> dict[str, Any]:
    """Evaluate ``cfg.checkpoint`` and write the outputs; returns the metrics dict."""
    torch.manual_seed(int(cfg.seed))
    settings = settings_from_config(cfg)
    precision = resolve_precision(cfg.precision, cfg.device)
    model, model_config = load_model(str(cfg.checkpoint), cfg, name=cfg.name, precision=precision)
    windows, info = load_windows(
        cfg, image_size=model_config.image_size, num_segments=settings.num_segments
    )
    result = evaluate(model, windows, settings, data_info=info)
    paths = write_outputs(result, cfg.output_dir, windows=windows, figures=bool(cfg.plots))
    print(f"[dlam-evaluate] {result.metrics['informativeness']['verdict']}")
    print(f"[dlam-evaluate] wrote {paths['metrics']} and {paths['report']}")
    return result.metrics


@with_preset("evaluate")
@hydra.main(config_path=CONFIG_PATH, config_name="evaluate", version_base="1.3")
def main(cfg: DictConfig) -> None:
    """Hydra entry point (``dlam-evaluate``)."""
    run(cfg)


if __name__ == "__main__":
    main()
