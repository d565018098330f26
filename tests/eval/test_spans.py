"""Relation residuals and reconstruction sweeps on latents whose answers are known exactly."""

from __future__ import annotations

import math

import pytest
import torch
from eval_fakes import (
    AddDecoder,
    CopyDecoder,
    FrameDifferenceEncoder,
    fake_model,
    random_windows,
)

from dlam.eval import (
    COPY_SOURCE,
    EvalModel,
    constant_latent_reference,
    cumulative_latents,
    direct_latents,
    encode_windows,
    psnr,
    reconstruction_sweep,
    relation_sweep,
    window_pairs,
)
from dlam.eval.metrics import MAX_PSNR
from dlam.modules import build_model
from dlam.variants import get_variant

SPANS = list(range(1, 11))


def _relations(mode: str, operator: str) -> dict[str, torch.Tensor]:
    encoder = FrameDifferenceEncoder(mode=mode, num_latents=2, latent_dim=8, project=True)
    model = fake_model(encoder, CopyDecoder(), "alam" if operator == "additive" else "dlam")
    latents = encode_windows(model, random_windows()["pixels"], batch_size=4)
    return relation_sweep(latents, SPANS, operator=operator, shuffle=torch.arange(6).roll(1))


def _probe_value(h: int) -> float:
    return 2 * (math.sqrt(h) - 1) / (math.sqrt(h) + 1)


class TestWindowPairs:
    def test_pairs(self):
        pairs = window_pairs(3)
        assert pairs == [(0, 1), (1, 2), (2, 3), (0, 2), (0, 3), (1, 0), (2, 0), (3, 0)]
        assert len(window_pairs(10)) == len(set(window_pairs(10))) == 29

    def test_encoding_does_not_depend_on_batching(self, tiny_config):
        encoder, decoder = build_model(tiny_config, "dlam")
        model = EvalModel(encoder.eval(), decoder.eval(), get_variant("dlam"))
        pixels = random_windows(5, num_segments=3)["pixels"]
        a = encode_windows(model, pixels, batch_size=5)
        b = encode_windows(model, pixels, batch_size=2)
        torch.testing.assert_close(a.loc, b.loc, atol=1e-5, rtol=1e-5)
        assert a.loc.shape == (8, 5, tiny_config.num_latents, tiny_config.latent_dim)
        assert a.log_var is not None


class TestRelationResiduals:
    def test_additive_latent(self):
        """z(i→j) = f(j) − f(i): reversal exact; the additive operator composes exactly; the
        length-aware probe sees z_direct = Σ z_i = √h C_h, i.e. the constant-vector value."""
        r = _relations("additive", "additive")
        assert r["r_rev"].abs().max() < 1e-5
        assert r["r_comp_operator"].abs().max() < 1e-5
        expected = torch.tensor([_probe_value(h) for h in SPANS]).expand_as(r["r_comp"])
        torch.testing.assert_close(r["r_comp"], expected.float(), atol=1e-5, rtol=1e-5)

    def test_length_normalized_latent(self):
        """z(i→j) = (f(j) − f(i)) / √(j − i): the probe C_h reproduces z_direct exactly."""
        r = _relations("normalized", "normalized")
        assert r["r_comp"].abs().max() < 1e-5
        assert r["r_rev"].abs().max() < 1e-5
        # the pairwise normalized operator equals the probe at h = 2 only
        assert r["r_comp_operator"][:, :2].abs().max() < 1e-5
        assert (r["r_comp_operator"][:, 2:] > 1e-3).all()

    @pytest.mark.parametrize("operator", ["additive", "normalized"])
    def test_constant_latent_matches_reference(self, operator):
        r = _relations("constant", operator)
        ref = constant_latent_reference(SPANS, operator=operator)
        for name in ("r_comp", "r_rev", "r_comp_operator"):
            torch.testing.assert_close(
                r[name].mean(0), torch.tensor(ref[name]), atol=1e-5, rtol=1e-5
            )
        assert ref["r_comp"] == pytest.approx([_probe_value(h) for h in SPANS])
        assert ref["r_rev"] == pytest.approx([2.0] * len(SPANS))
        if operator == "additive":
            assert ref["r_comp_operator"] == pytest.approx([2 * (h - 1) / (h + 1) for h in SPANS])

    def test_shuffled_references_are_reported(self):
        r = _relations("additive", "additive")
        assert r["r_rev_shuffled"].shape == (6, 10)
        assert (r["r_rev_shuffled"] > 0.1).all()


class TestReconstructionSweep:
    def _sweep(self, variant: str):
        model = fake_model(FrameDifferenceEncoder(mode="additive"), AddDecoder(), variant)
        windows = random_windows(4, num_segments=5)
        latents = encode_windows(model, windows["pixels"], batch_size=3)
        spans = [1, 2, 3, 4, 5]
        conditions = {
            "direct": direct_latents(latents, spans),
            "cumulative": cumulative_latents(
                latents, spans, operator=model.variant.operator, rho=0.0
            ),
        }
        sweep = reconstruction_sweep(
            model, windows["pixels"], conditions, spans, batch_size=3, num_examples=2
        )
        return sweep, windows

    def test_perfect_decoder(self):
        sweep, _ = self._sweep("alam")
        for name in ("direct", "cumulative"):
            assert (sweep.metrics[name]["psnr"] > 90).all()
            torch.testing.assert_close(
                sweep.metrics[name]["ssim"], torch.ones(4, 5), atol=1e-4, rtol=0
            )

    def test_copy_source_is_exact(self):
        sweep, windows = self._sweep("alam")
        frames = windows["pixels"].float() / 255
        for h in range(1, 6):
            expected = psnr(frames[:, 0], frames[:, h])
            torch.testing.assert_close(sweep.metrics[COPY_SOURCE]["psnr"][:, h - 1], expected)
        assert (sweep.metrics[COPY_SOURCE]["psnr"] < MAX_PSNR).all()

    def test_normalized_cumulative_is_not_additive(self):
        sweep, _ = self._sweep("dlam")
        assert (sweep.metrics["direct"]["psnr"] > 90).all()
        assert (sweep.metrics["cumulative"]["psnr"][:, 1:] < 60).all()

    def test_examples_kept(self):
        sweep, _ = self._sweep("alam")
        assert sweep.examples["source"].shape == (2, 3, 16, 16)
        assert sweep.examples["direct"].shape == (2, 5, 3, 16, 16)

    def test_bad_condition_shape(self):
        model = fake_model(FrameDifferenceEncoder(), AddDecoder())
        with pytest.raises(ValueError, match="condition 'direct'"):
            reconstruction_sweep(
                model,
                random_windows(2, 5)["pixels"],
                {"direct": torch.zeros(2, 3, 4, 4)},
                [1, 2, 3, 4, 5],
            )


def test_translation_windows_carry_the_pan():
    from dlam.eval import sprite_eval_windows

    windows = sprite_eval_windows(3, gap=2, num_segments=2, image_size=16, video="translation")
    assert windows["pixels"].shape == (3, 3, 3, 16, 16)
    shift = windows["displacement"][0, 0].long()  # (row, col) motion of the crop over a segment
    a, b = windows["pixels"][0, 0].float(), windows["pixels"][0, 1].float()
    dy, dx = shift.tolist()
    ys, yt = slice(max(dy, 0), 16 + min(dy, 0)), slice(max(-dy, 0), 16 + min(-dy, 0))
    xs, xt = slice(max(dx, 0), 16 + min(dx, 0)), slice(max(-dx, 0), 16 + min(-dx, 0))
    torch.testing.assert_close(a[:, ys, xs], b[:, yt, xt])  # the target is the shifted source
