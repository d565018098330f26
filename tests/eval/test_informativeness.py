"""z ablations, norms, active dimensions and the collapse verdict."""

from __future__ import annotations

import pytest
import torch
from eval_fakes import AddDecoder, CopyDecoder, FrameDifferenceEncoder, fake_model, random_windows

from dlam.eval import (
    CollapseThresholds,
    EvalSettings,
    WindowLatents,
    active_dimensions,
    collapse_verdict,
    evaluate,
    latent_norms,
)

SETTINGS = EvalSettings(relation_spans=4, reconstruction_spans=3, batch_size=4, num_examples=1)


def _latents(loc: torch.Tensor, log_var: torch.Tensor | None) -> WindowLatents:
    """Two adjacent pairs only: ``loc`` ``[2, W, K, d]``."""
    return WindowLatents([(0, 1), (1, 2)], loc, log_var)


class TestZAblations:
    def test_decoder_that_ignores_z(self):
        model = fake_model(FrameDifferenceEncoder(mode="additive"), CopyDecoder())
        info = evaluate(model, random_windows(6, 4), SETTINGS).metrics["informativeness"]
        assert info["gap_zero_db"]["mean"] == [0.0, 0.0, 0.0]
        assert info["gap_shuffled_db_mean"] == 0.0
        assert info["collapsed"]
        assert any("ignores the latent" in r for r in info["reasons"])
        assert info["verdict"].startswith("COLLAPSED")

    def test_perfect_decoder_is_informative(self):
        model = fake_model(FrameDifferenceEncoder(mode="additive"), AddDecoder())
        metrics = evaluate(model, random_windows(6, 4), SETTINGS).metrics
        info = metrics["informativeness"]
        assert not info["collapsed"], info["verdict"]
        assert info["gap_zero_db_mean"] > 10
        assert info["beats_copy_source"]
        # the change region: the true z is exact, copy-source is not
        assert min(info["change_psnr"]["true_z"]["mean"]) > 90
        assert max(info["change_psnr"]["copy_source"]["mean"]) < 20
        refs = info["residual_references"]
        assert refs["constant_latent"]["r_rev"] == pytest.approx([2.0] * 4)
        assert refs["measured"]["r_rev"] == pytest.approx([0.0] * 4, abs=1e-5)


class TestNormsAndActiveDims:
    def test_norms(self):
        loc = torch.zeros(2, 3, 2, 4)
        loc[..., 0, :] = 0.5  # token 0: norm 1; token 1: 0
        norms = latent_norms(_latents(loc, None))
        assert norms["mean_norm"] == pytest.approx(1.0)
        assert norms["mean_norm_per_token"] == pytest.approx([1.0, 0.0])
        assert norms["rms_per_element"] == pytest.approx(0.5 / 2**0.5)

    def test_kl_measure(self):
        loc = torch.zeros(2, 5, 1, 4)
        loc[..., :2] = 1.0  # KL ½ on two of four dims, 0 elsewhere
        out = active_dimensions(
            _latents(loc, torch.zeros_like(loc)),
            distributional=True,
            thresholds=CollapseThresholds(),
        )
        assert out["active_fraction"] == out["active_fraction_kl"] == pytest.approx(0.5)
        assert "KL" in out["active_measure"]
        assert out["active_fraction_var"] == 0.0  # the means do not vary

    def test_variance_measure_for_points(self):
        loc = torch.zeros(2, 5, 1, 4)
        loc[..., 0, 0] = torch.arange(5.0)  # only dim 0 varies across transitions
        out = active_dimensions(
            _latents(loc, None), distributional=False, thresholds=CollapseThresholds()
        )
        assert out["active_fraction"] == pytest.approx(0.25)
        assert out["active_fraction_kl"] is None
        assert "variance" in out["active_measure"]


class TestVerdict:
    def _verdict(self, **overrides):
        values = dict(
            zero_gap_db=5.0,
            shuffled_gap_db=3.0,
            rms=0.5,
            active_fraction=0.5,
            direct_gain_db=2.0,
            thresholds=CollapseThresholds(),
        )
        return collapse_verdict(**{**values, **overrides})

    def test_informative(self):
        v = self._verdict()
        assert not v["collapsed"] and v["verdict"].startswith("Informative")

    def test_tiny_norm_collapses(self):
        v = self._verdict(rms=1e-6)
        assert v["collapsed"] and "collapsed" in v["reasons"][0]

    def test_not_beating_copy_source_is_a_warning(self):
        v = self._verdict(direct_gain_db=-0.3)
        assert not v["collapsed"] and not v["beats_copy_source"]
        assert "copy-source" in v["verdict"]

    def test_nan_gap_collapses(self):
        assert self._verdict(zero_gap_db=float("nan"))["collapsed"]


def test_small_informative_latent_is_not_called_collapsed():
    from dlam.eval import CollapseThresholds, collapse_verdict

    verdict = collapse_verdict(
        zero_gap_db=3.9,
        shuffled_gap_db=3.8,
        rms=0.05,
        active_fraction=0.0,  # no dimension's variance reaches the absolute 0.01
        direct_gain_db=3.6,
        thresholds=CollapseThresholds(),
        active_measure="variance of the point embedding across transitions > 0.01",
    )
    assert not verdict["collapsed"]
    (warning,) = [w for w in verdict["warnings"] if "activity threshold" in w]
    assert "(variance of the point embedding across transitions > 0.01)" in warning
    assert "the decode gaps above decide collapse" in warning
    collapsed = collapse_verdict(
        zero_gap_db=0.0,
        shuffled_gap_db=0.0,
        rms=0.05,
        active_fraction=0.0,
        direct_gain_db=1.0,
        thresholds=CollapseThresholds(),
    )
    assert collapsed["collapsed"]
