"""Evaluation outputs (metrics.json, figures, report.md), comparison tables, the recipes."""

from __future__ import annotations

import json
import math

import pytest
import torch
from eval_fakes import AddDecoder, CopyDecoder, FrameDifferenceEncoder, fake_model
from hydra import compose, initialize_config_dir
from tiny_model import TINY_MODEL_SIZES

from dlam.data.synthetic import make_sprite_video
from dlam.eval import (
    EvalModel,
    EvalSettings,
    evaluate,
    render_tables,
    sprite_eval_windows,
    unique_names,
    write_outputs,
)
from dlam.eval.report import FIGURES, render_report
from dlam.modules import build_model
from dlam.recipes import CONFIG_DIR, compare
from dlam.recipes import evaluate as evaluate_recipe
from dlam.variants import get_variant

SETTINGS = EvalSettings(batch_size=8, num_examples=2)
TOP_KEYS = {
    "schema_version",
    "model",
    "data",
    "settings",
    "spans",
    "relations",
    "reconstruction",
    "bands",
    "informativeness",
    "action_probe",
    "variance",
    "seconds",
}
TINY = [f"untrained.model.{key}={value}" for key, value in TINY_MODEL_SIZES.items()]
RECIPE_OVERRIDES = [
    *TINY,
    "synthetic=true",
    "precision=fp32",
    "gap=1",
    "num_windows=8",
    "eval.batch_size=8",
    "synthetic_data.sprite_size=4",
    "synthetic_data.num_episodes=4",
]


@pytest.fixture(scope="module")
def windows():
    return sprite_eval_windows(
        8, gap=1, num_segments=10, image_size=16, sprite_size=4, num_episodes=4
    )


@pytest.fixture(scope="module")
def dlam_result(windows):
    from dlam.modules import ModelConfig

    encoder, decoder = build_model(ModelConfig(**TINY_MODEL_SIZES), "dlam")
    model = EvalModel(encoder.eval(), decoder.eval(), get_variant("dlam"), 0.2, name="tiny-dlam")
    return evaluate(model, windows, SETTINGS, data_info={"gap": 1, "source": "test"})


class TestOutputs:
    def test_metrics_schema(self, dlam_result):
        m = dlam_result.metrics
        assert set(m) == TOP_KEYS
        assert m["spans"]["relation"] == list(range(1, 11))
        assert m["spans"]["reconstruction_frames"] == [1, 2, 3, 4, 5]
        assert len(m["relations"]["r_comp"]["mean"]) == 10
        assert len(m["reconstruction"]["direct"]["psnr"]["mean"]) == 5
        assert set(m["bands"]) == {"1k-2k", "3k-5k", "6k-10k"}
        assert m["bands"]["6k-10k"]["direct_psnr"] is not None  # NaN until serialized
        assert m["action_probe"]["target"] == "displacement"
        assert m["variance"]["status"] == "ok" and m["variance"]["rho"] == pytest.approx(0.2)
        assert m["reconstruction"]["lpips"].startswith("not computed")

    def test_files_are_written(self, dlam_result, windows, tmp_path):
        paths = write_outputs(dlam_result, tmp_path, windows=windows)
        metrics = json.loads((tmp_path / "metrics.json").read_text())
        assert metrics["bands"]["6k-10k"]["direct_psnr"] is None  # no reconstruction that far
        for name in FIGURES.values():
            assert (tmp_path / name).stat().st_size > 1000
        report = paths["report"].read_text()
        assert "collapsed" in report.lower()
        assert metrics["informativeness"]["verdict"] in report
        for name in FIGURES.values():
            assert f"({name})" in report
        assert "LPIPS: not computed" in report

    def test_report_opens_with_the_grid_then_the_gaps_sigma_rho_and_preset(
        self, dlam_result, windows, tmp_path
    ):
        metrics = {
            **dlam_result.metrics,
            "model": {
                **dlam_result.metrics["model"],
                "preset": {"name": "synthetic_pan", "departures": ["model_size.fusion=early"]},
            },
        }
        report = render_report(metrics, dict(FIGURES)).split("\n\n")
        assert report[1] == f"![reconstruction grid]({FIGURES['grid']})"
        assert report[2].startswith("Held-out windows, one per row: source | target")
        inf = metrics["informativeness"]
        zero = sum(inf["gap_zero_db"]["mean"]) / len(inf["gap_zero_db"]["mean"])
        other = sum(inf["gap_shuffled_db"]["mean"]) / len(inf["gap_shuffled_db"]["mean"])
        summary = report[4].splitlines()
        assert f"**{zero:+.2f} dB**" in summary[0] and f"**{other:+.2f} dB**" in summary[0]
        sigma = metrics["variance"]["sigma"]["mean"]
        assert f"σ: mean {sigma:.4f}" in summary[1] and "ρ = 0.2000" in summary[1]
        assert summary[2] == (
            "- trained under `preset=synthetic_pan`; departures from the paper: "
            "`model_size.fusion=early`"
        )
        assert report[5] == f"![relation residuals]({FIGURES['relations']})"
        without = render_report(dlam_result.metrics, dict(FIGURES))
        assert "trained under" not in without

    def test_point_variant_skips_variance(self, windows, tmp_path):
        model = fake_model(
            FrameDifferenceEncoder(mode="additive", num_latents=2, latent_dim=8, project=True),
            CopyDecoder(),
        )
        result = evaluate(model, windows, SETTINGS)
        assert result.metrics["variance"]["status"] == "skipped"
        write_outputs(result, tmp_path, windows=windows)  # no ellipses, no gap tables
        assert "point-valued" in (tmp_path / "report.md").read_text()


class TestTables:
    def test_render_tables(self, dlam_result, windows):
        oracle = evaluate(fake_model(FrameDifferenceEncoder(), AddDecoder()), windows, SETTINGS)
        text = render_tables({"tiny-dlam": dlam_result.metrics, "oracle": oracle.metrics})
        for heading in ("Relation residuals", "copy-source", "Table 3", "Informativeness"):
            assert heading in text
        ablation = text.split("Table 3")[1].split("##")[0]
        assert "| tiny-dlam |" in ablation and "| oracle |" in ablation
        assert "n/a" in ablation  # LPIPS
        assert "*constant latent*" in text

    def test_render_tables_needs_metrics(self):
        with pytest.raises(ValueError):
            render_tables({})


def _compose(name: str, overrides: list[str]):
    with initialize_config_dir(config_dir=CONFIG_DIR, version_base="1.3"):
        return compose(config_name=name, overrides=overrides)


class TestRecipes:
    def test_evaluate_recipe(self, tmp_path):
        cfg = _compose(
            "evaluate",
            [
                "checkpoint=untrained:dlam",
                f"output_dir={tmp_path}",
                "plots=false",
                *RECIPE_OVERRIDES,
            ],
        )
        metrics = evaluate_recipe.run(cfg)
        assert metrics["model"]["untrained"] is True
        assert (tmp_path / "metrics.json").exists() and (tmp_path / "report.md").exists()

    def test_compare_recipe(self, tmp_path):
        cfg = _compose(
            "compare",
            [
                "checkpoints=[untrained:alam,untrained:dlam]",
                f"output_dir={tmp_path}",
                "per_model_reports=false",
                *RECIPE_OVERRIDES,
            ],
        )
        by_name = compare.run(cfg)
        assert list(by_name) == ["alam-untrained", "dlam-untrained"]
        saved = json.loads((tmp_path / "comparison.json").read_text())
        assert set(saved) == set(by_name)
        text = (tmp_path / "comparison.md").read_text()
        assert "| alam-untrained |" in text and "relations_vs_span.png" in text

    def test_evaluate_recipe_on_a_dataset(self, tmp_path):
        """The on-disk path: dlam.data's writer, sample_eval_windows and the summed actions."""
        from dlam.data import EpisodeDatasetWriter

        video = make_sprite_video(8, 12, image_size=16, sprite_size=4, seed=3)
        with EpisodeDatasetWriter(
            tmp_path / "data", cameras=["corner2"], resolution=16, fps=10, heldout_fraction=0.5
        ) as writer:
            for e in range(8):
                writer.add_episode(
                    {"corner2": video.frames[e]},
                    task="sprites",
                    actions=torch.randn(12, 3),
                    states=torch.zeros(12, 1),
                    success=True,
                    instruction="move",
                    source=f"sprites/{e}",
                )
        overrides = [o for o in RECIPE_OVERRIDES if o != "synthetic=true"]
        cfg = _compose(
            "evaluate",
            [
                "checkpoint=untrained:alam",
                f"data_path={tmp_path / 'data'}",
                f"output_dir={tmp_path / 'out'}",
                "plots=false",
                *overrides,
            ],
        )
        metrics = evaluate_recipe.run(cfg)
        assert metrics["data"]["camera"] == "corner2"
        assert metrics["action_probe"]["target"] == "action_sum"
        assert len(metrics["action_probe"]["r2_per_dim"]) == 3

    def test_missing_data_is_a_clear_error(self, tmp_path):
        cfg = _compose("evaluate", ["checkpoint=untrained:dlam", *TINY])
        with pytest.raises(ValueError, match="data_path"):
            evaluate_recipe.run(cfg)

    def test_unique_names(self):
        assert unique_names(["runs/a/ckpt.pt", "other/a/ckpt.pt"], None) == ["a", "a-2"]
        with pytest.raises(ValueError, match="distinct"):
            unique_names(["x", "y"], ["n", "n"])


def test_variance_report_spreads_across_transitions_and_dimensions() -> None:
    """σ = exp(ℓ/2) per transition; the spread across transitions is each dimension's standard
    deviation over the transitions, averaged over dimensions; across dims, of the mean σ."""
    from dlam.eval.latents import WindowLatents
    from dlam.eval.variance import variance_report
    from dlam.variants import get_variant

    # 1 window, 2 adjacent transitions (pairs 0->1, 1->2) and the span-2 pair, K = 1, d = 2
    log_var = torch.tensor([[[[0.0, 0.0]]], [[[2.0 * math.log(3.0), 0.0]]], [[[0.0, 0.0]]]])
    latents = WindowLatents([(0, 1), (1, 2), (0, 2)], torch.zeros(3, 1, 1, 2), log_var)
    report = variance_report(latents, variant=get_variant("dlam"), rho=0.0, bounds=None, spans=[])
    # dim 0: σ = 1 then 3 (mean 2, sample std √2); dim 1: σ = 1, 1 (mean 1, std 0)
    assert report["sigma"]["mean"] == pytest.approx(1.5)
    assert report["sigma"]["std_across_dims"] == pytest.approx(math.sqrt(0.5))
    assert report["sigma"]["std_across_transitions"] == pytest.approx(math.sqrt(2.0) / 2)
    # ℓ: dim 0 is 0 then 2 ln 3 (sample std √2 ln 3), dim 1 constant
    assert report["log_var_std_across_transitions"] == pytest.approx(
        math.sqrt(2.0) * math.log(3) / 2
    )


def test_reversal_log_variance_residual_is_forward_against_backward() -> None:
    """Reversal keeps the variance: the residual is mean |ℓ(a → a + k) − ℓ(a + k → a)|."""
    from dlam.eval.latents import WindowLatents
    from dlam.eval.variance import variance_report
    from dlam.variants import get_variant

    # 2 windows, one segment, K = 1, d = 2: forward and backward log-variances
    forward = torch.tensor([[[1.0, 2.0]], [[0.0, -1.0]]])
    backward = torch.tensor([[[0.5, 2.0]], [[1.0, -1.0]]])
    log_var = torch.stack([forward, backward])  # [pairs, W, K, d]
    latents = WindowLatents([(0, 1), (1, 0)], torch.zeros(2, 2, 1, 2), log_var)
    report = variance_report(latents, variant=get_variant("dlam"), rho=0.0, bounds=None, spans=[1])
    # |1 - 0.5|, 0, |0 - 1|, 0 -> mean 0.375
    assert report["reversal_log_var_gap"] == {"spans": [1], "mean_abs": [pytest.approx(0.375)]}
    assert report["composition_log_var_gap"]["model_rho"] == [0.0]  # one segment composes to itself
