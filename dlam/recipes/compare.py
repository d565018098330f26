"""Evaluate several checkpoints on the same held-out windows and write comparison tables.

Examples::

    python -m dlam.recipes.compare checkpoints=[runs/alam/ckpt.pt,runs/dlam/ckpt.pt] \
        names=[ALAM,DLAM] data_path=data/mt50 out_dir=eval/compare
    python -m dlam.recipes.compare checkpoints=[untrained:alam,untrained:dlam] synthetic=true

Writes ``<out_dir>/comparison.md`` (tables rendered by :func:`dlam.eval.render_tables`, overlay
figures), ``comparison.json`` (``{name: metrics}``) and, with ``per_model_reports``, one
evaluation folder per model.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import hydra
import torch
from omegaconf import DictConfig

from dlam.eval import evaluate, jsonable, render_tables, write_outputs
from dlam.eval.plots import plot_reconstruction_curves, plot_relation_curves
from dlam.precision import resolve_precision
from dlam.recipes.evaluate import (
    CONFIG_PATH,
    default_name,
    load_model,
    load_windows,
    settings_from_config,
)

__all__ = ["main", "run", "unique_names"]


def unique_names(checkpoints: list[str], names: list[str] | None) -> list[str]:
    """One distinct label per checkpoint (given names, else folder names with ``-2``, ``-3``…)."""
    if names is not None:
        if len(names) != len(checkpoints):
            raise ValueError(f"{len(names)} names for {len(checkpoints)} checkpoints")
        if len(set(names)) != len(names):
            raise ValueError(f"names must be distinct, got {names}")
        return list(names)
    out: list[str] = []
    for checkpoint in checkpoints:
        base, name, i = default_name(checkpoint), default_name(checkpoint), 1
        while name in out:
            i += 1
            name = f"{base}-{i}"
        out.append(name)
    return out


def run(cfg: DictConfig) -> dict[str, dict[str, Any]]:
    """Evaluate every checkpoint on one set of windows; returns ``{name: metrics}``."""
    checkpoints = [str(c) for c in cfg.checkpoints]
    if not checkpoints:
        raise ValueError("checkpoints is empty")
    names = unique_names(checkpoints, list(cfg.names) if cfg.names is not None else None)
    settings = settings_from_config(cfg)
    out_dir = Path(cfg.out_dir)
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
            write_outputs(result, out_dir / model.name, windows=windows, figures=bool(cfg.plots))
        print(f"[dlam-compare] {model.name}: {result.metrics['informativeness']['verdict']}")
    out_dir.mkdir(parents=True, exist_ok=True)
    figures = ""
    if cfg.plots:
        plot_relation_curves(metrics_by_name, out_dir / "relations_vs_span.png")
        plot_reconstruction_curves(metrics_by_name, out_dir / "psnr_vs_span.png")
        figures = (
            "![relation residuals](relations_vs_span.png)\n\n"
            "![reconstruction](psnr_vs_span.png)\n\n"
        )
    (out_dir / "comparison.json").write_text(
        json.dumps(metrics_by_name, indent=2, allow_nan=False) + "\n"
    )
    header = (
        f"# Transition-representation comparison\n\n{len(names)} models on the same "
        f"{info.get('source')} windows ({windows.batch_size[0]} windows, k = {info['gap']}).\n\n"
        + figures
    )
    (out_dir / "comparison.md").write_text(header + render_tables(metrics_by_name))
    print(f"[dlam-compare] wrote {out_dir / 'comparison.md'}")
    return metrics_by_name


@hydra.main(config_path=CONFIG_PATH, config_name="compare", version_base="1.3")
def main(cfg: DictConfig) -> None:
    """Hydra entry point."""
    run(cfg)


if __name__ == "__main__":
    main()
