"""Fake results-store inputs for the results tests: a metrics file's fields and one seed of a
``dlam-experiment`` folder."""

from __future__ import annotations

import json
import statistics

SPANS = [1, 2, 3, 4]
BANDS = {"1k-2k": [1, 2], "3k-5k": [3, 4]}


def fake_metrics(
    *, r_comp: list[float], r_rev: list[float], psnr: list[float], gap: float, collapsed: bool
) -> dict:
    """The fields of a ``metrics.json`` that the results document reads, with band means of the
    given per-span curves (band 1k–2k = spans 1–2, band 3k–5k = spans 3–4)."""

    def band_mean(curve: list[float], band: str) -> float:
        lo, hi = BANDS[band]
        return statistics.fmean(v for v, h in zip(curve, SPANS, strict=True) if lo <= h <= hi)

    bands = {
        b: {
            "r_comp": band_mean(r_comp, b),
            "r_rev": band_mean(r_rev, b),
            "direct_psnr": band_mean(psnr, b) + 1.0,
            "cumulative_psnr": band_mean(psnr, b),
            "direct_ssim": 0.5,
            "cumulative_ssim": 0.4,
            "copy_source_psnr": 20.0,
            "direct_gain_psnr": band_mean(psnr, b) + 1.0 - 20.0,
        }
        for b in BANDS
    }
    gap_curve = [gap - 0.5, gap, gap, gap + 0.5]  # its span mean is ``gap``
    return {
        "settings": {"bands": BANDS},
        "bands": bands,
        "relations": {"r_comp": {"mean": r_comp}, "r_rev": {"mean": r_rev}},
        "reconstruction": {
            "direct": {"psnr": {"mean": [p + 1.0 for p in psnr]}},
            "cumulative": {"psnr": {"mean": psnr}},
        },
        "informativeness": {
            "collapsed": collapsed,
            "gap_zero_db_mean": gap,
            "spans": SPANS,
            "gap_zero_db": {"mean": gap_curve},
            "psnr_zero_z": {"mean": [p + 1.0 - g for p, g in zip(psnr, gap_curve, strict=True)]},
            "gap_shuffled_db_mean": gap / 2,
            "mean_norm": 1.0,
            "active_fraction": 0.5,
            "change_psnr": {"true_z": {"mean": [25.0, 27.0]}, "copy_source": {"mean": [20.0]}},
            "residual_references": {
                "spans": SPANS,
                "constant_latent": {"r_rev": [2.0, 2.0, 2.0, 2.0]},
            },
        },
        "action_probe": {"status": "ok", "r2_mean": 0.75},
    }


def write_experiment_seed(
    source,
    seed: int,
    *,
    gap: float = 4.0,
    info: dict | None = None,
    evaluation: str = "30",
    data_path=None,
) -> None:
    """One seed of a ``dlam-experiment`` folder (a lam run and its compare) under ``source``,
    and the folder's ``run_info.json`` (``info``, default: 100 steps); the run's config names
    the dataset ``data_path`` when given."""
    metrics = {
        "lam": fake_metrics(
            r_comp=[0.5] * 4, r_rev=[1.0] * 4, psnr=[20.0] * 4, gap=gap, collapsed=False
        )
    }
    compare = source / f"seed{seed}" / "compare"
    (compare / ".hydra").mkdir(parents=True)
    (compare / "comparison.json").write_text(json.dumps(metrics))
    (compare / "wall_s").write_text(evaluation)
    run = source / f"seed{seed}" / "lam"
    (compare / ".hydra" / "config.yaml").write_text(f"names: [lam]\ncheckpoints: ['{run}']\n")
    (run / ".hydra").mkdir(parents=True)
    data = "" if data_path is None else f"data:\n  path: '{data_path}'\n"
    (run / ".hydra" / "config.yaml").write_text("trainer:\n  steps: 100\n  batch_size: 8\n" + data)
    (run / "wall_s").write_text("200")
    curve = run / "logs" / "scalars" / "train" / "loc_abs_mean.csv"
    curve.parent.mkdir(parents=True)
    curve.write_text("50,0.5\n100,0.25\n")
    info = info if info is not None else {"settings": {"steps": "100"}}
    (source / "run_info.json").write_text(json.dumps(info))
