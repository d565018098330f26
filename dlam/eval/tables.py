"""Markdown tables generated from ``metrics.json`` dicts (one per paper table), for
``comparison.md`` and for regenerating docs from stored metrics files."""

from __future__ import annotations

import math
from typing import Any

__all__ = [
    "ablation_table",
    "fmt",
    "informativeness_table",
    "markdown_table",
    "reconstruction_table",
    "relations_table",
    "render_tables",
]

_NA = "n/a"


def fmt(value: Any, digits: int = 3, *, signed: bool = False) -> str:
    """A number for a table cell; ``None`` and NaN print as ``n/a``, strings pass through."""
    if isinstance(value, str):
        return value
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return _NA
    if isinstance(value, bool):
        return "yes" if value else "no"
    return f"{value:+.{digits}f}" if signed else f"{value:.{digits}f}"


def markdown_table(header: list[str], rows: list[list[str]]) -> str:
    """A GitHub-flavoured markdown table."""
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join(" --- " for _ in header) + "|"]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines)


def _band(metrics: dict[str, Any], band: str) -> dict[str, Any]:
    try:
        return metrics["bands"][band]
    except KeyError:
        have = sorted(metrics.get("bands", {}))
        raise KeyError(f"metrics lack band {band!r}; have {have}") from None


def _lpips_cell(entry: dict[str, Any]) -> str:
    value = entry.get("lpips")
    return fmt(value, 4) if isinstance(value, int | float) else _NA


def relations_table(metrics_by_name: dict[str, dict[str, Any]], bands: list[str]) -> str:
    """R_comp / R_rev (length-aware probe) per span band, with the constant-latent value."""
    header = ["model"] + [f"R_comp {b}" for b in bands] + [f"R_rev {b}" for b in bands]
    rows = [
        [name]
        + [fmt(_band(m, b)["r_comp"], 4) for b in bands]
        + [fmt(_band(m, b)["r_rev"], 4) for b in bands]
        for name, m in metrics_by_name.items()
    ]
    first = next(iter(metrics_by_name.values()))
    ref = first["informativeness"]["residual_references"]
    spans = ref["spans"]
    const_row = ["*constant latent*"]
    for name in ("r_comp", "r_rev"):
        for b in bands:
            lo, hi = first["settings"]["bands"][b]
            picked = [
                v for v, h in zip(ref["constant_latent"][name], spans, strict=True) if lo <= h <= hi
            ]
            const_row.append(fmt(sum(picked) / len(picked), 4) if picked else _NA)
    return markdown_table(header, rows + [const_row])


def reconstruction_table(metrics_by_name: dict[str, dict[str, Any]], band: str) -> str:
    """Direct and cumulative PSNR / SSIM over a band, next to copy-source and the gain over it."""
    header = [
        "model",
        "direct PSNR",
        "direct SSIM",
        "cumul. PSNR",
        "cumul. SSIM",
        "copy-source PSNR",
        "copy-source SSIM",
        "direct gain (dB)",
        "cumul. gain (dB)",
    ]
    rows = []
    for name, m in metrics_by_name.items():
        e = _band(m, band)
        rows.append(
            [
                name,
                fmt(e["direct_psnr"], 2),
                fmt(e["direct_ssim"], 4),
                fmt(e["cumulative_psnr"], 2),
                fmt(e["cumulative_ssim"], 4),
                fmt(e["copy_source_psnr"], 2),
                fmt(e["copy_source_ssim"], 4),
                fmt(e["direct_gain_psnr"], 2, signed=True),
                fmt(e["cumulative_gain_psnr"], 2, signed=True),
            ]
        )
    return markdown_table(header, rows)


def ablation_table(metrics_by_name: dict[str, dict[str, Any]], band: str = "3k-5k") -> str:
    """The paper's Table 3 layout: cumulative PSNR / SSIM / LPIPS and R_comp / R_rev over a band."""
    header = ["variant", "PSNR ↑", "SSIM ↑", "LPIPS ↓", "R_comp ↓", "R_rev ↓"]
    rows = []
    for name, m in metrics_by_name.items():
        e = _band(m, band)
        rows.append(
            [
                name,
                fmt(e["cumulative_psnr"], 3),
                fmt(e["cumulative_ssim"], 4),
                _lpips_cell(e),
                fmt(e["r_comp"], 4),
                fmt(e["r_rev"], 4),
            ]
        )
    return markdown_table(header, rows)


def informativeness_table(metrics_by_name: dict[str, dict[str, Any]]) -> str:
    """Collapse flag, z-ablation gaps, norms, active dimensions, change-region PSNR, probe R²."""
    header = [
        "model",
        "collapsed",
        "true z − z=0 (dB)",
        "true z − other z (dB)",
        "mean ‖μ‖",
        "RMS/elem",
        "active dims",
        "change PSNR (true z / copy)",
        "probe R²",
    ]
    rows = []
    for name, m in metrics_by_name.items():
        inf, probe = m["informativeness"], m["action_probe"]
        change = inf["change_psnr"]
        cp_true = _mean_of(change["true_z"]["mean"])
        cp_copy = _mean_of(change["copy_source"]["mean"])
        measure = "KL" if inf["active_fraction_kl"] is not None else "var"
        rows.append(
            [
                name,
                fmt(inf["collapsed"]),
                fmt(inf["gap_zero_db_mean"], 2, signed=True),
                fmt(inf["gap_shuffled_db_mean"], 2, signed=True),
                fmt(inf["mean_norm"], 3),
                fmt(inf["rms_per_element"], 4),
                f"{fmt(inf['active_fraction'], 2)} ({measure})",
                f"{fmt(cp_true, 2)} / {fmt(cp_copy, 2)}",
                fmt(probe.get("r2_mean"), 3) if probe["status"] == "ok" else "skipped",
            ]
        )
    return markdown_table(header, rows)


def _mean_of(values: list[float | None]) -> float:
    finite = [v for v in values if v is not None and math.isfinite(v)]
    return sum(finite) / len(finite) if finite else math.nan


def render_tables(metrics_by_name: dict[str, dict[str, Any]]) -> str:
    """All comparison tables as one markdown document body.

    Args:
        metrics_by_name: ``{label: metrics}``, ``metrics.json`` dicts evaluated on the same
            windows (the relations table's constant-latent row and the copy-source columns assume
            it).

    Returns:
        Markdown: relations per span band, reconstruction over 3k–5k vs copy-source, the Table 3
        ablation layout (cumulative decoding, 3k–5k) and the informativeness table, each with a
        short heading and the notes it needs.
    """
    if not metrics_by_name:
        raise ValueError("render_tables needs at least one metrics dict")
    first = next(iter(metrics_by_name.values()))
    bands = list(first["bands"])
    lpips = first["reconstruction"].get("lpips")
    lpips_note = f"LPIPS: {lpips}." if isinstance(lpips, str) else ""
    verdicts = "\n".join(
        f"- **{name}**: {m['informativeness']['verdict']}" for name, m in metrics_by_name.items()
    )
    parts = [
        "## Relation residuals by span band (length-aware probe; lower is better)",
        relations_table(metrics_by_name, bands),
        "A constant non-zero latent scores the last row; an exactly-zero latent scores 0 "
        "(check the informativeness table before reading low residuals as consistency).",
        "## Reconstruction over 3k–5k vs copy-source",
        reconstruction_table(metrics_by_name, "3k-5k"),
        lpips_note,
        "## Ablation layout (paper Table 3): cumulative decoding, averaged over 3k–5k",
        ablation_table(metrics_by_name, "3k-5k"),
        "## Informativeness",
        informativeness_table(metrics_by_name),
        "Active dims: fraction of K·d dimensions with mean KL > threshold (KL) or, for point "
        "variants, variance of the mean across transitions > threshold (var). Probe R²: ridge "
        "probe from k-gap means to the summed action (or synthetic displacement), split by "
        "episode.",
        verdicts,
    ]
    return "\n\n".join(part for part in parts if part) + "\n"
