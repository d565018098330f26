"""PSNR, SSIM, change-region PSNR, LPIPS status and per-window summaries against hand values."""

from __future__ import annotations

import math

import pytest
import torch

from dlam.eval import LPIPS_NOTE, change_mask, lpips_status, masked_psnr, psnr, ssim, summarize
from dlam.eval.metrics import MAX_PSNR
from dlam.eval.stats import band_mean


class TestPSNR:
    def test_known_mse(self):
        target = torch.full((2, 3, 8, 8), 0.5)
        pred = target + torch.tensor([0.1, 0.01]).view(2, 1, 1, 1)  # MSE 1e-2 and 1e-4
        torch.testing.assert_close(psnr(pred, target), torch.tensor([20.0, 40.0]))

    def test_perfect_prediction_is_capped(self):
        x = torch.rand(3, 3, 8, 8)
        assert (psnr(x, x) == MAX_PSNR).all()

    def test_prediction_is_clamped(self):
        target = torch.ones(1, 3, 4, 4)
        assert psnr(target + 5.0, target).item() == MAX_PSNR

    def test_shape_mismatch(self):
        with pytest.raises(ValueError, match=r"\[B, C, H, W\]"):
            psnr(torch.rand(1, 3, 4, 4), torch.rand(1, 3, 4, 5))


class TestSSIM:
    def test_identical_is_one(self):
        x = torch.rand(2, 3, 16, 16)
        torch.testing.assert_close(ssim(x, x), torch.ones(2))

    def test_noise_lowers_ssim(self):
        x = torch.rand(2, 3, 16, 16)
        assert (ssim((x + 0.3 * torch.randn_like(x)).clamp(0, 1), x) < 0.9).all()

    def test_small_images_shrink_the_window(self):
        x = torch.rand(1, 3, 8, 8)
        torch.testing.assert_close(ssim(x, x), torch.ones(1))


class TestChangeRegion:
    def test_mask_and_masked_psnr(self):
        source = torch.zeros(2, 3, 4, 4)
        target = source.clone()
        target[0, :, :2] = 1.0  # half of image 0 changes; image 1 does not
        mask = change_mask(source, target, threshold=0.1)
        assert mask.shape == (2, 1, 4, 4)
        assert mask[0].sum() == 8 and mask[1].sum() == 0
        # copy-source on the change region: error 1 everywhere in it -> 0 dB; empty mask -> NaN.
        value = masked_psnr(source, target, mask)
        assert value[0].item() == pytest.approx(0.0)
        assert math.isnan(value[1].item())


def test_lpips_is_a_note_not_a_number():
    assert lpips_status() == LPIPS_NOTE


class TestSummaries:
    def test_mean_std_stderr(self):
        s = summarize(torch.tensor([1.0, 2.0, 3.0, float("nan")]))
        assert s["mean"] == pytest.approx(2.0)
        assert s["std"] == pytest.approx(1.0)
        assert s["stderr"] == pytest.approx(1.0 / math.sqrt(3))
        assert s["count"] == 3

    def test_per_span_lists(self):
        s = summarize(torch.tensor([[1.0, 4.0], [3.0, 8.0]]))
        assert s["mean"] == pytest.approx([2.0, 6.0])

    def test_band_mean(self):
        assert band_mean([1.0, 2.0, 3.0, 4.0], [1, 2, 3, 4], (3, 4)) == pytest.approx(3.5)
        assert math.isnan(band_mean([1.0], [1], (3, 5)))


def test_ssim_matches_pytorch_msssim():
    from pytorch_msssim import ssim as reference

    x = torch.rand(4, 3, 24, 20)
    y = (x + 0.2 * torch.randn_like(x)).clamp(0, 1)
    expected = reference(y, x, data_range=1.0, size_average=False, win_size=11)
    torch.testing.assert_close(ssim(y, x), expected, atol=1e-5, rtol=1e-5)
