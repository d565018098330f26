"""Evaluate several checkpoints on the same held-out windows and write comparison tables.

Examples::

    python -m dlam.recipes.compare checkpoints=[runs/pretrain/alam-seed0,runs/pretrain/dlam-seed0] \
        names=[ALAM,DLAM] data_path=data/mt50 output_dir=eval/compare
    python -m dlam.recipes.compare checkpoints=[untrained:alam,untrained:dlam] synthetic=true

Writes ``<output_dir>/comparison.md`` (tables rendered by :func:`dlam.eval.render_tables`, overlay
figures), ``comparison.json`` (``{name: metrics}``) and, with ``per_model_reports``, one
evaluation folder per model (:func:`dlam.eval.write_comparison`, :func:`dlam.eval.write_outputs`).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import hydra
import torch
from omegaconf import DictConfig

from dlam.configs.presets import with_preset
from dlam.eval import (
    evaluate,
    jsonable,
    load_model,
    load_windows,
    settings_from_config,
    unique_names,
    write_comparison,
    write_outputs,
)
from dlam.precision import resolve_precision
from dlam.recipes import CONFIG_PATH

__all__ = ["main", "run"]


def run(cfg: DictConfig) -> dict[str, dict[str, Any]]:
    """Evaluate every checkpoint on one set of windows; returns ``{name: metrics}``."""
    checkpoints = [str(c) for c in cfg.checkpoints]
    if not checkpoints:
        raise ValueError("checkpoints is empty")
    names = unique_names(checkpoints, list(cfg.names) if cfg.names is not None else None)
    settings = settings_from_config(cfg)
    output_dir = Path(cfg.output_dir)
    precision = resolve_precision(cfg.precision, cfg.device)
    models = [
        load_model(c, cfg, name=n, precision=precision)
        for c, n in zip(checkpoints, names, strict=True)
    ]
    sizes = {config.image_size for _, config in models}
    if len(sizes) != 1:
        raise ValueError(f"the checkpoints expect different frame sizes {sorted(sizes)}")
    torch.manual_seed(int(cfg.seed))
    windows, info = load_windows(cfg, image_size=sizes.pop(), num_segments=settings.num_segments)
    metrics_by_name: dict[str, dict[str, Any]] = {}
    for model, _ in models:
        result = evaluate(model, windows, settings, data_info=info)
        metrics_by_name[model.name] = jsonable(result.metrics)
        if cfg.per_model_reports:
            write_outputs(result, output_dir / model.name, windows=windows, figures=bool(cfg.plots))
        print(f"[dlam-compare] {model.name}: {result.metrics['informativeness']['verdict']}")
    path = write_comparison(
        metrics_by_name,
        output_dir,
        data_info=info,
        num_windows=windows.batch_size[0],
        figures=bool(cfg.plots),
    )
    print(f"[dlam-compare] wrote {path}")
    return metrics_by_name


@with_preset("compare")
@hydra.main(config_path=CONFIG_PATH, config_name="compare", version_base="1.3")
def main(cfg: DictConfig) -> None:
    """Hydra entry point (``dlam-compare``)."""
    run(cfg)


if __name__ == "__main__":
    main()
