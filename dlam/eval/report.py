"""One evaluation's outputs: ``metrics.json``, PNG figures and a ``report.md`` showing them."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from tensordict import TensorDictBase

from dlam.configs.presets import departures_markdown
from dlam.eval.action_probe import PROBE_TARGET_KEYS
from dlam.eval.plots import (
    plot_latent_pca,
    plot_reconstruction_curves,
    plot_reconstruction_grid,
    plot_reconstruction_strip,
    plot_relation_curves,
)
from dlam.eval.spans import COPY_SOURCE
from dlam.eval.suite import EvalResult, jsonable
from dlam.eval.tables import fmt, markdown_table, reconstruction_table, relations_table

__all__ = ["FIGURES", "render_report", "save_figures", "write_metrics", "write_outputs"]

#: Figure file names written by :func:`save_figures`.
FIGURES: dict[str, str] = {
    "grid": "reconstruction_grid.png",
    "relations": "relations_vs_span.png",
    "reconstruction": "psnr_vs_span.png",
    "strip": "reconstruction_strip.png",
    "pca": "latent_pca.png",
}


def write_metrics(metrics: dict[str, Any], path: str | Path) -> Path:
    """Write ``metrics`` as strict JSON (NaN becomes ``null``)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(jsonable(metrics), indent=2, allow_nan=False) + "\n")
    return path


def _span_labels(m: dict[str, Any]) -> list[str]:
    """``a+<frames>`` (or ``a+<h>k``) of each reconstruction span."""
    if "reconstruction_frames" in m["spans"]:
        return [f"a+{f}" for f in m["spans"]["reconstruction_frames"]]
    return [f"a+{h}k" for h in m["spans"]["reconstruction"]]


def save_figures(
    result: EvalResult, out_dir: str | Path, *, windows: TensorDictBase | None = None
) -> dict[str, str]:
    """Write the five figures of one evaluation.

    Args:
        result: what :func:`~dlam.eval.suite.evaluate` returned.
        out_dir: the output folder.

    Keyword Args:
        windows: the evaluated windows; when they carry a probe target, PCA points are coloured
            by its norm.

    Returns:
        ``{figure: file name}`` relative to ``out_dir`` (keys of :data:`FIGURES`).
    """
    out_dir = Path(out_dir)
    m = result.metrics
    name = m["model"]["name"]
    plot_reconstruction_grid(
        result.sweep.examples,
        out_dir / FIGURES["grid"],
        title=f"{name}: held-out windows, target {_span_labels(m)[0]}",
    )
    plot_relation_curves({name: m}, out_dir / FIGURES["relations"])
    plot_reconstruction_curves({name: m}, out_dir / FIGURES["reconstruction"])
    plot_reconstruction_strip(result.sweep.examples, _span_labels(m), out_dir / FIGURES["strip"])
    loc, log_var = result.latents.chain(result.latents.num_segments)
    color, label = None, ""
    if windows is not None:
        key = next((k for k in PROBE_TARGET_KEYS if k in windows.keys()), None)
        if key is not None:
            target = windows.get(key).float()[:, : loc.shape[1]]
            color, label = target.norm(dim=-1).flatten(), f"‖{key}‖"
    plot_latent_pca(
        loc.flatten(0, 1).flatten(1),
        None if log_var is None else log_var.flatten(0, 1).flatten(1),
        out_dir / FIGURES["pca"],
        color=color,
        color_label=label,
        title=f"{name}: held-out k-gap means (PCA), 1-σ ellipses",
    )
    return dict(FIGURES)


def _image(alt: str, file: str | None) -> str:
    return f"![{alt}]({file})" if file else ""


def _cell(value: Any) -> str:
    """A provenance value: floats to 4 significant digits, the rest as text."""
    return f"{value:.4g}" if isinstance(value, float) else str(value)


def _percent(fraction: float | None) -> str:
    return "n/a" if fraction is None else f"{fmt(100 * fraction, 1)}%"


def _pm(summary: dict[str, Any], i: int, digits: int) -> str:
    """``mean ± stderr`` of span ``i`` of a summary."""
    return f"{fmt(summary['mean'][i], digits)} ± {fmt(summary['stderr'][i], digits)}"


def _per_span_rows(m: dict[str, Any]) -> tuple[list[str], list[list[str]]]:
    rel, ref = m["relations"], m["informativeness"]["residual_references"]
    frames = m["spans"].get("relation_frames") or m["spans"]["relation"]
    header = [
        "span",
        "R_comp",
        "const.",
        "other window",
        "R_rev",
        "const.",
        "other window",
        f"R_comp ({m['model']['operator']} op.)",
        "const.",
    ]
    rows = []
    for i, f in enumerate(frames):
        rows.append(
            [
                str(f),
                _pm(rel["r_comp"], i, 4),
                fmt(ref["constant_latent"]["r_comp"][i], 4),
                fmt(ref["shuffled_window"]["r_comp"][i], 4),
                _pm(rel["r_rev"], i, 4),
                fmt(ref["constant_latent"]["r_rev"][i], 4),
                fmt(ref["shuffled_window"]["r_rev"][i], 4),
                fmt(rel["r_comp_operator"]["mean"][i], 4),
                fmt(ref["constant_latent"]["r_comp_operator"][i], 4),
            ]
        )
    return header, rows


def _reconstruction_rows(m: dict[str, Any]) -> tuple[list[str], list[list[str]]]:
    rec = m["reconstruction"]
    frames = m["spans"].get("reconstruction_frames") or m["spans"]["reconstruction"]
    header = [
        "span",
        "direct PSNR",
        "direct SSIM",
        "cumul. PSNR",
        "cumul. SSIM",
        "copy PSNR",
        "copy SSIM",
        "direct gain",
        "cumul. gain",
    ]
    gain = rec["gain_over_copy_source"]
    rows = []
    for i, f in enumerate(frames):
        rows.append(
            [
                str(f),
                _pm(rec["direct"]["psnr"], i, 2),
                fmt(rec["direct"]["ssim"]["mean"][i], 4),
                _pm(rec["cumulative"]["psnr"], i, 2),
                fmt(rec["cumulative"]["ssim"]["mean"][i], 4),
                fmt(rec[COPY_SOURCE]["psnr"]["mean"][i], 2),
                fmt(rec[COPY_SOURCE]["ssim"]["mean"][i], 4),
                fmt(gain["direct"]["psnr"]["mean"][i], 2, signed=True),
                fmt(gain["cumulative"]["psnr"]["mean"][i], 2, signed=True),
            ]
        )
    return header, rows


def _verdict_lines(inf: dict[str, Any]) -> str:
    """The collapse flag with its reasons and warnings as a list."""
    lines = [f"**Collapsed: {'YES' if inf['collapsed'] else 'no'}.**"]
    lines += [f"- reason: {reason}" for reason in inf["reasons"]]
    lines += [f"- warning: {warning}" for warning in inf["warnings"]]
    if len(lines) == 1:
        lines.append("- no reason or warning: the latent carries window-specific information")
    return "\n".join(lines)


def _informativeness_section(m: dict[str, Any]) -> str:
    inf = m["informativeness"]
    frames = m["spans"].get("reconstruction_frames") or m["spans"]["reconstruction"]
    rows = []
    for i, f in enumerate(frames):
        rows.append(
            [
                str(f),
                fmt(inf["psnr_true_z"]["mean"][i], 2),
                fmt(inf["psnr_zero_z"]["mean"][i], 2),
                fmt(inf["psnr_shuffled_z"]["mean"][i], 2),
                fmt(inf["gap_zero_db"]["mean"][i], 2, signed=True),
                fmt(inf["gap_shuffled_db"]["mean"][i], 2, signed=True),
                fmt(inf["change_psnr"]["true_z"]["mean"][i], 2),
                fmt(inf["change_psnr"]["zero_z"]["mean"][i], 2),
                fmt(inf["change_psnr"]["copy_source"]["mean"][i], 2),
            ]
        )
    table = markdown_table(
        [
            "span",
            "PSNR true z",
            "PSNR z = 0",
            "PSNR other z",
            "gap vs z = 0",
            "gap vs other z",
            "change PSNR true z",
            "change PSNR z = 0",
            "change PSNR copy",
        ],
        rows,
    )
    tokens = ", ".join(fmt(v, 3) for v in inf["mean_norm_per_token"])
    kl = inf["active_fraction_kl"]
    lines = [
        "## Informativeness",
        _verdict_lines(inf),
        table,
        "Direct decoding from O_a. *Change PSNR* is computed only on pixels where "
        f"max_c |target − source| > {m['settings']['change_threshold']} (windows without such "
        "pixels are skipped), so copy-source cannot score well on it.",
        f"- mean ‖μ‖ (Frobenius over K·d, held-out k-gap transitions): {fmt(inf['mean_norm'], 4)} "
        f"(std {fmt(inf['mean_norm_std'], 4)}); per token: {tokens}; RMS per element "
        f"{fmt(inf['rms_per_element'], 4)}",
        f"- active dimensions: {fmt(100 * inf['active_fraction'], 1)}% ({inf['active_measure']})"
        + (f"; by KL {fmt(100 * kl, 1)}%" if kl is not None else "")
        + f"; by variance of μ {fmt(100 * inf['active_fraction_var'], 1)}%",
        f"- zero latent: {inf['residual_references']['zero_latent']}",
    ]
    return "\n\n".join(lines)


def _probe_section(m: dict[str, Any]) -> str:
    p = m["action_probe"]
    if p["status"] != "ok":
        return f"## Action probe\n\nSkipped: {p['note']}."
    dims = ", ".join(fmt(v, 3) for v in p["r2_per_dim"])
    return (
        f"## Action probe\n\n{p['note']}.\n\n- R² mean **{fmt(p['r2_mean'], 3)}**; per dim: {dims}"
        f"\n- fit on {p['num_train']} transitions ({p['train_episodes']} episodes), scored on "
        f"{p['num_test']} ({p['test_episodes']} episodes); ridge λ = {p['ridge']}"
        + (" (cross-validated over the fit episodes)" if p.get("ridge_selected") else "")
    )


def _variance_section(m: dict[str, Any]) -> str:
    v = m["variance"]
    head = f"## Variance\n\nρ = {fmt(v['rho'], 4)}. "
    if v["status"] != "ok":
        return "\n\n".join([head + v["note"] + ".", *_true_uncertainty_lines(v)])
    s = v["sigma"]
    gap = v["composition_log_var_gap"]
    reversal = (v.get("reversal_log_var_gap") or {}).get("mean_abs") or [None] * len(gap["spans"])
    gap_rows = [
        [str(h), fmt(a, 4), fmt(b, 4), fmt(r, 4)]
        for h, a, b, r in zip(gap["spans"], gap["model_rho"], gap["rho_0"], reversal, strict=True)
    ]
    return "\n\n".join(
        [
            head + v["note"] + ".",
            f"- σ per dimension: mean {fmt(s['mean'], 4)}, std across dims "
            f"{fmt(s['std_across_dims'], 4)}, min {fmt(s['min'], 4)}, max {fmt(s['max'], 4)}, "
            f"median {fmt(s['median'], 4)}",
            f"- mean ℓ {fmt(v['log_var_mean'], 3)}; clip bounds {v['log_var_bounds']}; at lower "
            f"bound {_percent(v.get('fraction_at_lower_bound'))}, at upper bound "
            f"{_percent(v.get('fraction_at_upper_bound'))}",
            "Log-variance residuals: composition, mean |ℓ_direct − ℓ_composed| (normalized "
            "operator, left to right, with the model's ρ and with ρ = 0); reversal, mean "
            "|ℓ(a → a + hk) − ℓ(a + hk → a)|:",
            markdown_table(
                ["span (segments)", "composition, model ρ", "composition, ρ = 0", "reversal"],
                gap_rows,
            ),
            *_true_uncertainty_lines(v),
        ]
    )


def _summary_lines(m: dict[str, Any]) -> str:
    """Gaps averaged over spans, σ, ρ and the training preset, as a list."""
    inf, var, model = m["informativeness"], m["variance"], m["model"]
    sigma = var.get("sigma") or {}
    lines = [
        f"- true z over z = 0: **{fmt(inf.get('gap_zero_db_mean'), 2, signed=True)} dB**; over "
        f"another window's z: **{fmt(inf.get('gap_shuffled_db_mean'), 2, signed=True)} dB** "
        "(PSNR, averaged over the spans below)",
        f"- σ: mean {fmt(sigma.get('mean'), 4)}, spread across transitions "
        f"{fmt(sigma.get('std_across_transitions'), 4)}, across dimensions "
        f"{fmt(sigma.get('std_across_dims'), 4)}; ρ = {fmt(model.get('rho'), 4)}",
    ]
    preset = model.get("preset") or {}
    if preset.get("name"):
        departures = departures_markdown(preset.get("departures"))
        lines.append(
            f"- trained under `preset={preset['name']}`; departures from the paper: {departures}"
        )
    return "\n".join(lines)


def _true_uncertainty_lines(v: dict[str, Any]) -> list[str]:
    """σ against the video's known uncertainty level, when the windows carry one."""
    by_level = v.get("sigma_by_level")
    if by_level is None:
        return []
    line = f"Known uncertainty: Spearman(σ, level) = {fmt(v.get('true_uncertainty_spearman'), 3)}"
    if "sigma_displacement_spearman" in v:
        line += f"; Spearman(σ, |displacement|) = {fmt(v['sigma_displacement_spearman'], 3)}"
    rows = [
        [fmt(level, 3), str(count), fmt(mean, 4), fmt(std, 4)]
        for level, count, mean, std in zip(
            by_level["level"],
            by_level["num_windows"],
            by_level["sigma_mean"],
            by_level["sigma_std"],
            strict=True,
        )
    ]
    return [line + ".", markdown_table(["level", "windows", "mean σ", "std σ"], rows)]


def render_report(metrics: dict[str, Any], figures: dict[str, str] | None = None) -> str:
    """``report.md`` of one evaluation.

    Args:
        metrics: a ``metrics.json`` dict.
        figures: ``{figure: path relative to the report}`` (keys of :data:`FIGURES`); figures
            left out are not shown.

    Returns:
        Markdown text.
    """
    model, data = metrics["model"], metrics["data"]
    figures = figures or {}
    rel_header, rel_rows = _per_span_rows(metrics)
    rec_header, rec_rows = _reconstruction_rows(metrics)
    provenance = markdown_table(
        ["field", "value"],
        [[k, _cell(v)] for k, v in {**model, **{f"data.{k}": v for k, v in data.items()}}.items()],
    )
    collapsed = "YES" if metrics["informativeness"]["collapsed"] else "no"
    parts = [
        f"# Transition evaluation: {model['name']} ({model['variant']})",
        _image("reconstruction grid", figures.get("grid")),
        "Held-out windows, one per row: source | target | decoded with the true z | with z = 0 "
        "| with another window's z."
        if figures.get("grid")
        else "",
        f"**Verdict — collapsed: {collapsed}.** {metrics['informativeness']['verdict']}",
        _summary_lines(metrics),
        _image("relation residuals", figures.get("relations")),
        provenance,
        _informativeness_section(metrics),
        "## Relation residuals (paper Figure 4A)",
        "R_sym per window, mean ± s.e. over windows. *const.*: what a constant non-zero latent "
        "scores; *other window*: the right-hand side taken from another window. R_comp uses the "
        "length-aware probe C_h = Σ z_i / √h; the last columns compose with the model's own "
        "operator instead.",
        markdown_table(rel_header, rel_rows),
        "## Reconstruction (paper Figure 4B)",
        _image("PSNR vs span", figures.get("reconstruction")),
        markdown_table(rec_header, rec_rows),
        f"LPIPS: {metrics['reconstruction']['lpips']}.",
        _image("reconstruction strip", figures.get("strip")),
        "Rows per window: target, direct, cumulative, z = 0 (columns: span after the source).",
        "## Span-band summary",
        relations_table({model["name"]: metrics}, list(metrics["bands"])),
        reconstruction_table({model["name"]: metrics}, "3k-5k"),
        _probe_section(metrics),
        _variance_section(metrics),
        _image("PCA of held-out means", figures.get("pca")),
        f"*Evaluated in {fmt(metrics['seconds'], 1)} s.*",
    ]
    return "\n\n".join(part for part in parts if part) + "\n"


def write_outputs(
    result: EvalResult,
    out_dir: str | Path,
    *,
    windows: TensorDictBase | None = None,
    figures: bool = True,
) -> dict[str, Path]:
    """Write ``metrics.json``, the figures (unless ``figures=False``) and ``report.md``.

    Returns:
        ``{"metrics", "report", <figure>…}`` paths.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    written = save_figures(result, out_dir, windows=windows) if figures else {}
    metrics_path = write_metrics(result.metrics, out_dir / "metrics.json")
    report = out_dir / "report.md"
    report.write_text(render_report(result.metrics, written))
    paths = {name: out_dir / file for name, file in written.items()}
    return {"metrics": metrics_path, "report": report, **paths}
