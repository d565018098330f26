"""Figures of the evaluation (matplotlib, Agg backend): paper Figure 4 A/B curves, a reconstruction
strip and grid, and the PCA of held-out means with σ ellipses (Figure 3)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import torch  # noqa: E402
from matplotlib.patches import Ellipse  # noqa: E402

from dlam.eval.spans import COPY_SOURCE  # noqa: E402

__all__ = [
    "GRID_COLUMNS",
    "plot_latent_pca",
    "plot_reconstruction_curves",
    "plot_reconstruction_grid",
    "plot_reconstruction_strip",
    "plot_relation_curves",
    "projected_ellipses",
    "reconstruction_grid",
]

_REFERENCE_STYLE = {"color": "0.55", "linestyle": ":", "linewidth": 1.5}


def _span_axis(metrics: dict[str, Any], kind: str) -> tuple[list[int], str]:
    spans = metrics["spans"]
    frames = spans.get(f"{kind}_frames")
    if frames is not None:
        return frames, "span (frames)"
    return spans[kind], "span (segments of k frames)"


def _curve(ax: plt.Axes, x: list[int], summary: dict[str, Any], **style: Any) -> None:
    mean = [float("nan") if v is None else v for v in summary["mean"]]
    err = [0.0 if v is None else v for v in summary["stderr"]]
    ax.errorbar(x, mean, yerr=err, capsize=2, marker="o", markersize=3, **style)


def _save(fig: plt.Figure, path: str | Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)
    return path


def plot_relation_curves(metrics_by_name: dict[str, dict[str, Any]], path: str | Path) -> Path:
    """R_comp and R_rev against span for one or more models (paper Figure 4A).

    Dotted grey: what a constant latent scores (same for every model on the same spans).

    Args:
        metrics_by_name: ``{label: metrics}`` (``metrics.json`` dicts).
        path: the PNG to write.

    Returns:
        ``path``.
    """
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    first = next(iter(metrics_by_name.values()))
    x, xlabel = _span_axis(first, "relation")
    for ax, name, title in zip(
        axes, ("r_comp", "r_rev"), ("composition $R_{comp}$", "reversal $R_{rev}$"), strict=True
    ):
        for i, (label, metrics) in enumerate(metrics_by_name.items()):
            _curve(ax, x, metrics["relations"][name], label=label, color=f"C{i}")
            if len(metrics_by_name) == 1:
                shuffled = metrics["relations"][f"{name}_shuffled"]
                _curve(ax, x, shuffled, label="z from another window", color="C1", alpha=0.6)
        reference = first["informativeness"]["residual_references"]["constant_latent"][name]
        ax.plot(x, reference, label="constant latent", **_REFERENCE_STYLE)
        ax.set(title=title, xlabel=xlabel, ylabel="$R_{sym}$ (lower is better)")
        ax.set_ylim(bottom=0)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle("Relation residuals vs span (length-aware probe, per-window mean ± s.e.)")
    return _save(fig, path)


def plot_reconstruction_curves(
    metrics_by_name: dict[str, dict[str, Any]], path: str | Path
) -> Path:
    """PSNR and SSIM of direct and cumulative reconstruction against span (paper Figure 4B),
    with the copy-source baseline (dotted grey, from the first model's windows).

    Args:
        metrics_by_name: ``{label: metrics}``.
        path: the PNG to write.

    Returns:
        ``path``.
    """
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    first = next(iter(metrics_by_name.values()))
    x, xlabel = _span_axis(first, "reconstruction")
    for ax, metric, ylabel in zip(axes, ("psnr", "ssim"), ("PSNR (dB)", "SSIM"), strict=True):
        for i, (label, metrics) in enumerate(metrics_by_name.items()):
            rec = metrics["reconstruction"]
            _curve(ax, x, rec["direct"][metric], label=f"{label} direct", color=f"C{i}")
            _curve(
                ax,
                x,
                rec["cumulative"][metric],
                label=f"{label} cumulative",
                color=f"C{i}",
                linestyle="--",
            )
        _curve(
            ax,
            x,
            first["reconstruction"][COPY_SOURCE][metric],
            label="copy-source",
            **_REFERENCE_STYLE,
        )
        ax.set(title=ylabel, xlabel=xlabel, ylabel=ylabel)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle("Reconstruction vs span (higher is better; copy-source predicts the source)")
    return _save(fig, path)


def _mosaic(cells: list[list[torch.Tensor | None]], pad: int) -> torch.Tensor:
    """Tile ``[C, H, W]`` images (``None``: blank) into one ``[H', W', C]`` array, white gaps."""
    ref = next(c for row in cells for c in row if c is not None)
    channels, height, width = ref.shape
    out = torch.ones(
        channels, len(cells) * (height + pad) - pad, len(cells[0]) * (width + pad) - pad
    )
    for r, row in enumerate(cells):
        for c, cell in enumerate(row):
            if cell is not None:
                top, left = r * (height + pad), c * (width + pad)
                out[:, top : top + height, left : left + width] = cell.clamp(0, 1)
    return out.permute(1, 2, 0)


def plot_reconstruction_strip(
    examples: dict[str, torch.Tensor],
    span_labels: list[str],
    path: str | Path,
    *,
    rows: tuple[str, ...] = ("target", "direct", "cumulative", "zero"),
    max_windows: int = 3,
) -> Path:
    """Source, targets and reconstructions of a few windows, one column per span.

    Drawn as one image mosaic (a grid of subplots is slow to render).

    Args:
        examples: :attr:`~dlam.eval.spans.ReconstructionSweep.examples` (``"source"``
            ``[E, C, H, W]``, others ``[E, H, C, H, W]``).
        span_labels: one column title per span.
        path: the PNG to write.

    Keyword Args:
        rows: which entries to show per window, in order.
        max_windows: windows shown.

    Returns:
        ``path``.
    """
    rows = tuple(r for r in rows if r in examples)
    num = min(max_windows, examples["source"].shape[0])
    names = {
        "target": "target",
        "direct": "direct",
        "cumulative": "cumulative",
        "zero": "z = 0",
        "shuffled": "other z",
        COPY_SOURCE: "copy",
    }
    cells, labels = [], []
    for w in range(num):
        for r, row in enumerate(rows):
            source = examples["source"][w] if r == 0 else None
            cells.append([source] + [examples[row][w, c] for c in range(len(span_labels))])
            labels.append(f"#{w} {names.get(row, row)}")
    return _save_mosaic(cells, ["source", *span_labels], labels, path)


def _save_mosaic(
    cells: list[list[torch.Tensor | None]],
    column_labels: list[str],
    row_labels: list[str],
    path: str | Path,
    *,
    title: str = "",
) -> Path:
    """Draw :func:`_mosaic` of ``cells`` with a label per column (on top) and per row."""
    height, width = next(c for row in cells for c in row if c is not None).shape[-2:]
    pad = max(1, height // 16)
    image = _mosaic(cells, pad)
    cell_inches = 0.9
    fig, ax = plt.subplots(
        figsize=(1.4 + cell_inches * len(cells[0]), 0.5 + cell_inches * len(cells))
    )
    ax.imshow(image.numpy(), interpolation="nearest")
    ax.set_xticks([c * (width + pad) + width / 2 for c in range(len(cells[0]))])
    ax.set_xticklabels(column_labels, fontsize=8)
    ax.xaxis.tick_top()
    ax.set_yticks([r * (height + pad) + height / 2 for r in range(len(cells))])
    ax.set_yticklabels(row_labels, fontsize=7)
    ax.tick_params(length=0)
    for spine in ax.spines.values():
        spine.set_visible(False)
    if title:
        ax.set_title(title, fontsize=8, pad=18)
    return _save(fig, path)


#: The columns of :func:`reconstruction_grid`: ``{example entry: column label}``.
GRID_COLUMNS: dict[str, str] = {
    "source": "source",
    "target": "target",
    "direct": "true z",
    "zero": "z = 0",
    "shuffled": "other z",
}


def _grid_cells(
    examples: dict[str, torch.Tensor], columns: tuple[str, ...], span: int, max_windows: int | None
) -> list[list[torch.Tensor | None]]:
    missing = [c for c in columns if c not in examples]
    if missing:
        raise KeyError(f"the examples lack {missing}; they hold {sorted(examples)}")
    num = examples["source"].shape[0] if max_windows is None else max_windows
    num = min(num, examples["source"].shape[0])
    return [
        [examples[c][w] if c == "source" else examples[c][w, span] for c in columns]
        for w in range(num)
    ]


def reconstruction_grid(
    examples: dict[str, torch.Tensor],
    *,
    columns: tuple[str, ...] = tuple(GRID_COLUMNS),
    span: int = 0,
    max_windows: int | None = None,
) -> torch.Tensor:
    """One row per window, one column per entry of ``columns``, as one image.

    Args:
        examples: :attr:`~dlam.eval.spans.ReconstructionSweep.examples` (``"source"``
            ``[E, C, H, W]``, others ``[E, H, C, H, W]``).

    Keyword Args:
        columns: the entries shown, in order. Defaults to :data:`GRID_COLUMNS` (source | target
            | decoded with the true z | with z = 0 | with another window's z).
        span: which span (index into the sweep's spans) of the non-source entries.
        max_windows: rows shown (``None``: every example window).

    Returns:
        float ``[H', W', C]`` in [0, 1], white gaps between cells.
    """
    cells = _grid_cells(examples, columns, span, max_windows)
    return _mosaic(cells, max(1, examples["source"].shape[-2] // 16))


def plot_reconstruction_grid(
    examples: dict[str, torch.Tensor],
    path: str | Path,
    *,
    columns: tuple[str, ...] = tuple(GRID_COLUMNS),
    span: int = 0,
    max_windows: int | None = None,
    title: str = "",
) -> Path:
    """:func:`reconstruction_grid` drawn with column and row labels, written to ``path`` (PNG).

    Args:
        examples: as :func:`reconstruction_grid`.
        path: the PNG to write.

    Keyword Args:
        columns, span, max_windows: as :func:`reconstruction_grid`.
        title: figure title.

    Returns:
        ``path``.
    """
    cells = _grid_cells(examples, columns, span, max_windows)
    labels = [GRID_COLUMNS.get(c, c) for c in columns]
    return _save_mosaic(cells, labels, [f"#{w}" for w in range(len(cells))], path, title=title)


def projected_ellipses(
    var: torch.Tensor, basis: torch.Tensor
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """1-σ ellipses of diagonal Gaussians projected on a 2-D basis.

    The projected covariance ``Bᵀ diag(σ²) B = [[a, b], [b, c]]`` is diagonalized in closed form
    (no per-point eigensolver).

    Args:
        var: variances ``[N, F]``.
        basis: orthonormal projection ``[F, 2]``.

    Returns:
        ``(major, minor, angle)`` each ``[N]``: the semi-axes (σ along the principal directions)
        and the major axis' angle in degrees from the first basis vector.
    """
    a = (var * basis[:, 0].pow(2)).sum(-1)
    b = (var * basis[:, 0] * basis[:, 1]).sum(-1)
    c = (var * basis[:, 1].pow(2)).sum(-1)
    half_gap = (((a - c) / 2).pow(2) + b.pow(2)).sqrt()
    major = ((a + c) / 2 + half_gap).clamp_min(0).sqrt()
    minor = ((a + c) / 2 - half_gap).clamp_min(0).sqrt()
    return major, minor, torch.rad2deg(0.5 * torch.atan2(2 * b, a - c))


def plot_latent_pca(
    loc: torch.Tensor,
    log_var: torch.Tensor | None,
    path: str | Path,
    *,
    color: torch.Tensor | None = None,
    color_label: str = "",
    title: str = "",
    max_points: int = 400,
    max_ellipses: int = 40,
    seed: int = 0,
) -> Path:
    """Held-out means projected on their first two principal components, with 1-σ ellipses
    (the diagonal posterior covariance projected on the same plane) — paper Figure 3.

    Args:
        loc: means ``[N, K * d]``.
        log_var: log-variances ``[N, K * d]`` or ``None`` (point variants: no ellipses).
        path: the PNG to write.

    Keyword Args:
        color: a scalar per point ``[N]`` to colour by (e.g. displacement or action norm).
        color_label: its colour-bar label.
        title: figure title.
        max_points: points drawn (a random subset).
        max_ellipses: ellipses drawn (a random subset of the points).
        seed: subset seed.

    Returns:
        ``path``.
    """
    loc = loc.double()
    gen = torch.Generator().manual_seed(seed)
    keep = torch.randperm(loc.shape[0], generator=gen)[:max_points]
    centred = loc - loc.mean(0)
    evals, evecs = torch.linalg.eigh(centred.T @ centred)  # ascending; F x F is small
    basis = evecs[:, -2:].flip(1)  # [F, 2]: the first two principal axes
    explained = (
        evals[-2:].flip(0).clamp_min(0) / evals.clamp_min(0).sum().clamp_min(1e-12)
    ).tolist()
    xy = (centred @ basis)[keep]
    fig, ax = plt.subplots(figsize=(5.5, 4.6))
    c = color[keep].numpy() if color is not None else None
    points = ax.scatter(xy[:, 0], xy[:, 1], s=8, c=c, cmap="viridis", zorder=2)
    if color is not None:
        fig.colorbar(points, ax=ax, label=color_label)
    if log_var is not None:
        major, minor, angles = projected_ellipses(log_var.double().exp()[keep], basis)
        spread = float(xy.std(0).mean()) if xy.shape[0] > 1 else 0.0
        ax.text(
            0.02,
            0.02,
            f"median σ on the plane / spread of the means: "
            f"{float(major.median()) / max(spread, 1e-12):.2g}",
            transform=ax.transAxes,
            fontsize=8,
            color="C3",
        )
        for i in range(min(max_ellipses, keep.numel())):
            width, height, angle = 2 * float(major[i]), 2 * float(minor[i]), float(angles[i])
            ax.add_patch(
                Ellipse(
                    (float(xy[i, 0]), float(xy[i, 1])),
                    width,
                    height,
                    angle=angle,
                    fill=False,
                    alpha=0.35,
                    color="C3",
                    linewidth=0.8,
                    zorder=1,
                )
            )
    ax.set(
        xlabel=f"PC1 ({100 * explained[0]:.0f}% var.)",
        ylabel=f"PC2 ({100 * explained[1]:.0f}% var.)" if len(explained) > 1 else "PC2",
        title=title or "Held-out k-gap means (PCA) with 1-σ ellipses",
    )
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    return _save(fig, path)
