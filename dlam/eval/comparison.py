"""Several models' outputs on the same windows: ``comparison.json``, overlay figures and a
``comparison.md`` of side-by-side tables."""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from dlam.eval.plots import plot_reconstruction_curves, plot_relation_curves
from dlam.eval.report import FIGURES
from dlam.eval.tables import render_tables

__all__ = ["write_comparison"]


def write_comparison(
    metrics_by_name: Mapping[str, dict[str, Any]],
    out_dir: str | Path,
    *,
    data_info: Mapping[str, Any],
    num_windows: int,
    figures: bool = True,
) -> Path:
    """Write ``comparison.json`` (``{name: metrics}``, strict JSON), the relation and
    reconstruction overlays (with ``figures``) and ``comparison.md`` (a header naming the
    windows, the figures, then :func:`~dlam.eval.render_tables`).

    Args:
        metrics_by_name: model name -> its JSON-ready metrics (:func:`~dlam.eval.jsonable`).
        out_dir: where the files go (created).

    Keyword Args:
        data_info: the windows' provenance (``source``, ``gap``), as
            :func:`~dlam.eval.loading.load_windows` returns it.
        num_windows: how many windows every model saw.
        figures: also plot the overlay PNGs.

    Returns:
        The path of ``comparison.md``.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    shown = ""
    if figures:
        plot_relation_curves(metrics_by_name, out / FIGURES["relations"])
        plot_reconstruction_curves(metrics_by_name, out / FIGURES["reconstruction"])
        shown = (
            f"![relation residuals]({FIGURES['relations']})\n\n"
            f"![reconstruction]({FIGURES['reconstruction']})\n\n"
        )
    (out / "comparison.json").write_text(
        json.dumps(metrics_by_name, indent=2, allow_nan=False) + "\n"
    )
    header = (
        f"# Transition-representation comparison\n\n{len(metrics_by_name)} models on the same "
        f"{data_info.get('source')} windows ({num_windows} windows, k = {data_info['gap']}).\n\n"
        + shown
    )
    path = out / "comparison.md"
    path.write_text(header + render_tables(metrics_by_name))
    return path
