"""The synthetic videos with a known uncertainty level, the rank correlation, and σ against the
level in the variance report and the recipes' metrics.json."""

from __future__ import annotations

import json
import math

import pytest
import torch
from hydra import compose, initialize_config_dir
from tiny_model import TINY_MODEL_SIZES, TINY_PRETRAIN_OVERRIDES

from dlam.data.synthetic import (
    TRUE_UNCERTAINTY_KEY,
    make_translation_video,
    make_uncertain_translation_video,
    sample_sprite_triplets,
)
from dlam.eval import sprite_eval_windows
from dlam.eval.latents import WindowLatents
from dlam.eval.uncertainty import average_ranks, spearman, uncertainty_report
from dlam.eval.variance import variance_report
from dlam.recipes import CONFIG_DIR
from dlam.recipes import evaluate as evaluate_recipe
from dlam.variants import get_variant

LEVELS = [0.0, 0.5, 1.0, 2.0]


def _compose(name: str, overrides: list[str]):
    with initialize_config_dir(config_dir=CONFIG_DIR, version_base="1.3"):
        return compose(config_name=name, overrides=overrides)


class TestVideo:
    def test_deterministic_and_balanced(self):
        a = make_uncertain_translation_video(8, 12, image_size=16, noise_levels=LEVELS, seed=4)
        b = make_uncertain_translation_video(8, 12, image_size=16, noise_levels=LEVELS, seed=4)
        c = make_uncertain_translation_video(8, 12, image_size=16, noise_levels=LEVELS, seed=5)
        assert torch.equal(a.frames, b.frames) and torch.equal(a.noise_level, b.noise_level)
        assert not torch.equal(a.frames, c.frames)
        assert sorted(a.noise_level.tolist()) == sorted(LEVELS * 2)  # dealt evenly
        assert a.noise_kind == "motion" and a.frames.dtype == torch.uint8

    @pytest.mark.parametrize("noise", ["motion", "pixels"])
    def test_level_zero_is_the_translation_video(self, noise):
        clean = make_translation_video(8, 12, image_size=16, seed=2)
        video = make_uncertain_translation_video(8, 12, image_size=16, noise=noise, seed=2)
        zero = video.noise_level == 0
        assert zero.any() and (~zero).any()
        assert torch.equal(video.frames[zero], clean.frames[zero])
        assert torch.equal(video.positions[zero], clean.positions[zero])
        if noise == "pixels":  # the motion is the clean one everywhere; the frames differ
            assert torch.equal(video.positions, clean.positions)
            assert not torch.equal(video.frames[~zero], clean.frames[~zero])

    def test_motion_jitter_grows_with_the_level(self):
        levels = [0.0, 1.0, 3.0]
        video = make_uncertain_translation_video(
            30, 40, image_size=64, noise_levels=levels, max_speed=0.5, seed=0
        )
        steps = video.positions[:, 1:, 0] - video.positions[:, :-1, 0]  # [E, T - 1, 2]
        spread = steps.std(1).mean(-1)  # per episode, about its mean motion
        by_level = [float(spread[video.noise_level == s].mean()) for s in levels]
        assert by_level[0] < 0.6  # integer rounding only
        assert by_level[0] < by_level[1] < by_level[2]
        assert by_level[2] == pytest.approx(3.0, rel=0.3)  # bounces flip a few steps

    def test_pixel_noise_has_the_level_as_std(self):
        video = make_uncertain_translation_video(
            8, 6, image_size=32, noise="pixels", noise_levels=[0.0, 0.05, 0.1, 0.2], seed=1
        )
        clean = make_translation_video(8, 6, image_size=32, seed=1)
        residual = (video.frames.float() - clean.frames.float()) / 255
        for e in range(8):
            level = float(video.noise_level[e])
            assert float(residual[e].std()) == pytest.approx(level, rel=0.2, abs=0.003)

    def test_true_uncertainty(self):
        video = make_uncertain_translation_video(4, 12, image_size=16, seed=0)
        episode = torch.tensor([0, 1, 2, 3])
        assert torch.allclose(video.true_uncertainty(episode, 4), video.noise_level * 2.0)
        pixels = make_uncertain_translation_video(4, 12, image_size=16, noise="pixels", seed=0)
        assert torch.equal(pixels.true_uncertainty(episode, 4), pixels.noise_level)
        with pytest.raises(ValueError, match="no known"):
            make_translation_video(2, 4, image_size=16).true_uncertainty(episode[:2], 1)
        with pytest.raises(ValueError, match="noise="):
            make_uncertain_translation_video(2, 4, image_size=16, noise="blur")
        with pytest.raises(ValueError, match="non-negative"):
            make_uncertain_translation_video(2, 4, image_size=16, noise_levels=[-1.0])

    def test_triplets_and_windows_carry_the_truth(self):
        video = make_uncertain_translation_video(6, 12, image_size=16, seed=0)
        triplets = sample_sprite_triplets(video, 5, 3, generator=torch.Generator().manual_seed(0))
        expected = video.noise_level[triplets["episode"]] * math.sqrt(3)
        assert torch.allclose(triplets[TRUE_UNCERTAINTY_KEY], expected)
        assert (
            TRUE_UNCERTAINTY_KEY
            not in sample_sprite_triplets(make_translation_video(6, 12, image_size=16), 5, 3).keys()
        )
        windows = sprite_eval_windows(
            10,
            gap=2,
            num_segments=3,
            image_size=16,
            num_episodes=8,
            seed=3,
            video="pixel_noise_translation",
            noise_levels=[0.0, 0.1],
        )
        truth = make_uncertain_translation_video(
            8, 2 * 3 + 1 + 2, image_size=16, noise="pixels", noise_levels=[0.0, 0.1], seed=3
        ).noise_level[windows["episode"]]
        assert torch.equal(windows[TRUE_UNCERTAINTY_KEY], truth)


class TestSpearman:
    def test_average_ranks(self):
        ranks = average_ranks(torch.tensor([3.0, 1.0, 2.0, 2.0, 5.0, 2.0]))
        assert ranks.tolist() == [5.0, 1.0, 3.0, 3.0, 6.0, 3.0]

    def test_hand_computed_with_ties(self):
        # ranks x: 1, 2.5, 2.5, 4; y: 1, 3, 2, 4 → Σ dx dy = 4.5, Σ dx² = 4.5, Σ dy² = 5
        x, y = torch.tensor([1.0, 2.0, 2.0, 3.0]), torch.tensor([1.0, 3.0, 2.0, 4.0])
        assert spearman(x, y) == pytest.approx(3 / math.sqrt(10))

    def test_reference_values(self):
        # scipy.stats.spearmanr's documented example, and a perfect reversal
        x = torch.tensor([1.0, 2.0, 3.0, 4.0, 5.0])
        assert spearman(x, torch.tensor([5.0, 6.0, 7.0, 8.0, 7.0])) == pytest.approx(
            0.8207826816681233
        )
        assert spearman(x, -(x**3)) == pytest.approx(-1.0)

    def test_undefined_cases(self):
        assert math.isnan(spearman(torch.ones(4), torch.arange(4.0)))
        assert math.isnan(spearman(torch.tensor([1.0]), torch.tensor([2.0])))
        nan = torch.tensor([1.0, float("nan"), 3.0, 2.0])
        assert spearman(nan, torch.tensor([1.0, 9.0, 3.0, 2.0])) == pytest.approx(1.0)
        with pytest.raises(ValueError):
            spearman(torch.ones(3), torch.ones(4))

    def test_matches_scipy(self):
        stats = pytest.importorskip("scipy.stats")
        gen = torch.Generator().manual_seed(0)
        x = torch.randint(5, (200,), generator=gen).double()  # many ties
        y = x + torch.randn(200, generator=gen, dtype=torch.float64) * 2
        expected = stats.spearmanr(x.numpy(), y.round().numpy()).statistic
        assert spearman(x, y.round()) == pytest.approx(expected, abs=1e-12)

    def test_report_by_level(self):
        sigma = torch.tensor([1.0, 3.0, 2.0, 2.0, 4.0])
        truth = torch.tensor([0.0, 1.0, 0.0, 1.0, 2.0])
        report = uncertainty_report(sigma, truth)
        assert report["sigma_by_level"] == {
            "level": [0.0, 1.0, 2.0],
            "sigma_mean": [1.5, 2.5, 4.0],
            "sigma_std": [pytest.approx(math.sqrt(0.5)), pytest.approx(math.sqrt(0.5)), 0.0],
            "num_windows": [2, 2, 1],
        }
        assert (
            report["true_uncertainty_spearman"] == pytest.approx(spearman(sigma, truth))
            and "sigma_displacement_spearman" not in report
        )


def _latents(log_var_per_window: torch.Tensor) -> WindowLatents:
    """W windows of 2 segments (pairs 0→1, 1→2, 0→2, 1→0, 2→0), K = 1, d = 2."""
    pairs = [(0, 1), (1, 2), (0, 2), (1, 0), (2, 0)]
    w = log_var_per_window.shape[0]
    log_var = log_var_per_window.view(1, w, 1, 1).expand(len(pairs), w, 1, 2).clone()
    return WindowLatents(pairs, torch.zeros(len(pairs), w, 1, 2), log_var)


class TestVarianceReport:
    def test_sigma_ranked_against_the_truth(self):
        truth = torch.tensor([0.0, 0.0, 1.0, 1.0, 2.0, 2.0])
        latents = _latents(torch.tensor([0.0, 0.2, 0.4, 0.6, 0.8, 1.0]))
        displacement = torch.zeros(6, 3, 2)
        displacement[:, :, 0] = torch.tensor([6.0, 5.0, 4.0, 3.0, 2.0, 1.0])[:, None]
        report = variance_report(
            latents,
            variant=get_variant("dlam"),
            rho=0.0,
            bounds=None,
            spans=[2],
            true_uncertainty=truth,
            displacement=displacement,
        )
        assert report["status"] == "ok"
        assert report["true_uncertainty_spearman"] == pytest.approx(
            spearman(torch.arange(6.0), truth)
        )
        assert report["sigma_displacement_spearman"] == pytest.approx(-1.0)
        by_level = report["sigma_by_level"]
        assert by_level["level"] == [0.0, 1.0, 2.0] and by_level["num_windows"] == [2, 2, 2]
        expected = [(math.exp(0.0) + math.exp(0.1)) / 2, (math.exp(0.2) + math.exp(0.3)) / 2]
        assert by_level["sigma_mean"][:2] == pytest.approx(expected)
        assert "true_uncertainty_note" in report

    def test_without_truth_the_keys_are_absent(self):
        report = variance_report(
            _latents(torch.zeros(3)), variant=get_variant("dlam"), rho=0.0, bounds=None, spans=[]
        )
        assert "true_uncertainty_spearman" not in report and "sigma_by_level" not in report

    def test_fixed_and_point_variants(self):
        truth = torch.tensor([0.0, 1.0, 2.0])
        fixed = variance_report(
            _latents(torch.zeros(3)),
            variant=get_variant("dlam_mean_only"),
            rho=0.0,
            bounds=None,
            spans=[],
            true_uncertainty=truth,
        )
        assert fixed["status"] == "fixed" and math.isnan(fixed["true_uncertainty_spearman"])
        assert fixed["sigma_by_level"]["sigma_mean"] == [1.0, 1.0, 1.0]
        point = WindowLatents([(0, 1)], torch.zeros(1, 3, 1, 2), None)
        skipped = variance_report(
            point,
            variant=get_variant("alam"),
            rho=0.0,
            bounds=None,
            spans=[],
            true_uncertainty=truth,
        )
        assert skipped["status"] == "skipped" and "sigma_by_level" not in skipped


def test_pretrain_then_evaluate_writes_the_metric(tmp_path):
    """A few tiny steps on the jittered video, then the evaluation recipe on held-out windows."""
    from dlam.recipes.pretrain import run as pretrain

    run_dir = tmp_path / "run"
    cfg = _compose(
        "pretrain",
        [
            *TINY_PRETRAIN_OVERRIDES,
            "data=synthetic_uncertainty",
            "data.num_episodes=8",
            "data.episode_length=16",
            "data.gap=3",
            "model=dlam",
            f"output_dir={run_dir}",
        ],
    )
    pretrain(cfg)
    out = tmp_path / "eval"
    cfg = _compose(
        "evaluate",
        [
            f"checkpoint={run_dir}",
            f"output_dir={out}",
            "plots=false",
            "synthetic=true",
            "synthetic_data.video=jittered_translation",
            "++synthetic_data.noise_levels=[0.0,1.0]",
            "synthetic_data.num_episodes=8",
            "precision=fp32",
            "gap=3",
            "num_windows=16",
            "eval.batch_size=16",
            "eval.relation_spans=2",
            "eval.reconstruction_spans=2",
        ],
    )
    evaluate_recipe.run(cfg)
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["data"]["noise"] == "motion" and metrics["data"]["noise_levels"] == [0.0, 1.0]
    variance = metrics["variance"]
    assert variance["status"] == "ok"
    assert variance["sigma_by_level"]["level"] == [0.0, pytest.approx(math.sqrt(3))]
    assert sum(variance["sigma_by_level"]["num_windows"]) == 16
    spearman_value = variance["true_uncertainty_spearman"]
    assert spearman_value is None or -1.0 <= spearman_value <= 1.0
    assert "sigma_displacement_spearman" in variance
    assert "Known uncertainty" in (out / "report.md").read_text()


def test_compare_recipe_on_the_pixel_noise_video(tmp_path):
    from dlam.recipes import compare

    cfg = _compose(
        "compare",
        [
            "checkpoints=[untrained:alam,untrained:dlam,untrained:dlam_mean_only]",
            f"output_dir={tmp_path}",
            "per_model_reports=false",
            "plots=false",
            *(f"untrained.model.{key}={value}" for key, value in TINY_MODEL_SIZES.items()),
            "synthetic=true",
            "synthetic_data.video=pixel_noise_translation",
            "synthetic_data.num_episodes=4",
            "precision=fp32",
            "gap=1",
            "num_windows=8",
            "eval.batch_size=8",
        ],
    )
    compare.run(cfg)
    saved = json.loads((tmp_path / "comparison.json").read_text())
    assert "sigma_by_level" not in saved["alam-untrained"]["variance"]
    assert saved["dlam-untrained"]["data"]["noise_levels"] == [0.0, 0.05, 0.1, 0.2]  # defaults
    by_level = saved["dlam_mean_only-untrained"]["variance"]["sigma_by_level"]
    assert set(by_level["level"]) <= {0.0, 0.05, 0.1, 0.2} and len(by_level["level"]) >= 2
    assert by_level["sigma_mean"] == [1.0] * len(by_level["level"])
    assert saved["dlam-untrained"]["variance"]["true_uncertainty_spearman"] is not None
