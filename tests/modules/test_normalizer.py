"""Normalizer and feature statistics against hand-computed and numpy values."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from dlam.modules.normalization import (
    RELATIVE_STD_FLOOR,
    FeatureStats,
    Normalizer,
    compute_feature_stats,
    load_stats,
    save_stats,
)

#: Three rows of a 3-dim feature: columns with mean 2 / std √(2/3), mean 20 / std 10·√(2/3), and a
#: constant column (std 0: the floor applies).
ROWS = torch.tensor([[1.0, 10.0, 7.0], [2.0, 20.0, 7.0], [3.0, 30.0, 7.0]])
HAND_MEAN = torch.tensor([2.0, 20.0, 7.0])
HAND_STD = torch.tensor([(2 / 3) ** 0.5, 10 * (2 / 3) ** 0.5, 0.0])


class TestFeatureStats:
    def test_hand_values(self):
        stats = compute_feature_stats(ROWS)
        torch.testing.assert_close(stats.mean, HAND_MEAN)
        torch.testing.assert_close(stats.std, HAND_STD)
        torch.testing.assert_close(stats.min, torch.tensor([1.0, 10.0, 7.0]))
        torch.testing.assert_close(stats.max, torch.tensor([3.0, 30.0, 7.0]))
        assert stats.count == 3

    def test_matches_numpy_on_a_latent_shaped_feature(self):
        rows = torch.randn(50, 2, 3, dtype=torch.float64) * torch.tensor([0.003, 2.0, 5.0]) + 1.0
        stats = compute_feature_stats(rows.float())
        x = rows.float().double().numpy()
        np.testing.assert_allclose(stats.mean.numpy(), x.mean(0), rtol=1e-5, atol=1e-7)
        np.testing.assert_allclose(stats.std.numpy(), x.std(0), rtol=1e-5)
        np.testing.assert_allclose(stats.min.numpy(), x.min(0), rtol=1e-6)
        np.testing.assert_allclose(stats.max.numpy(), x.max(0), rtol=1e-6)

    def test_scale_floors_only_the_constant_dimension(self):
        scale = compute_feature_stats(ROWS).scale()
        rms = float(HAND_STD.pow(2).mean().sqrt())
        torch.testing.assert_close(scale[:2], HAND_STD[:2])
        assert float(scale[2]) == pytest.approx(RELATIVE_STD_FLOOR * rms, rel=1e-5)

    def test_tiny_feature_keeps_its_own_scale(self):
        # a DLAM-sized latent (RMS ~ 0.003) must not be floored to an absolute 1e-3-ish value
        rows = torch.randn(200, 4) * 0.003
        stats = compute_feature_stats(rows)
        torch.testing.assert_close(stats.scale(), stats.std)

    def test_no_rows(self):
        with pytest.raises(ValueError, match="at least one row"):
            compute_feature_stats(torch.zeros(0, 3))

    def test_file_round_trip(self, tmp_path):
        stats = {
            "action": compute_feature_stats(ROWS),
            "latent/cam": compute_feature_stats(torch.randn(9, 2, 4)),
        }
        loaded = load_stats(save_stats(tmp_path / "stats.safetensors", stats))
        assert set(loaded) == set(stats)
        for name, s in stats.items():
            assert loaded[name].count == s.count
            for field in ("mean", "std", "min", "max"):
                assert torch.equal(getattr(loaded[name], field), getattr(s, field))


class TestNormalizer:
    def test_round_trip_against_hand_mean_and_std(self):
        norm = Normalizer({"action": (3,)})
        norm.set_stats({"action": compute_feature_stats(ROWS)})
        z = norm.normalize("action", ROWS)
        floor = RELATIVE_STD_FLOOR * float(HAND_STD.pow(2).mean().sqrt())
        expected = (ROWS - HAND_MEAN) / torch.tensor([HAND_STD[0], HAND_STD[1], floor])
        torch.testing.assert_close(z, expected)
        torch.testing.assert_close(z[:, 0], torch.tensor([-1.0, 0.0, 1.0]) * 1.5**0.5)
        torch.testing.assert_close(norm.unnormalize("action", z), ROWS)
        # leading batch / chunk dimensions broadcast
        chunk = ROWS.expand(4, 3, 3)
        torch.testing.assert_close(
            norm.unnormalize("action", norm.normalize("action", chunk)), chunk
        )

    def test_state_dict_carries_the_statistics(self):
        stats = FeatureStats(
            mean=torch.tensor([[1.0, 2.0]]),
            std=torch.tensor([[3.0, 4.0]]),
            min=torch.zeros(1, 2),
            max=torch.ones(1, 2),
            count=5,
        )
        norm = Normalizer({"latent/cam": (1, 2)})
        norm.set_stats({"latent/cam": stats})
        other = Normalizer({"latent/cam": (1, 2)})
        other.load_state_dict(norm.state_dict())
        x = torch.tensor([[[7.0, 10.0]]])
        torch.testing.assert_close(other.normalize("latent/cam", x), torch.tensor([[[2.0, 2.0]]]))

    def test_none_is_the_identity_without_buffers(self):
        norm = Normalizer({"action": (3,)}, mode="none")
        assert norm.state_dict() == {}
        assert norm.normalize("action", ROWS) is ROWS
        assert norm.unnormalize("action", ROWS) is ROWS

    def test_refusals(self):
        with pytest.raises(ValueError, match="mean_std"):
            Normalizer({"action": (3,)}, mode="min_max")
        norm = Normalizer({"action": (3,)})
        with pytest.raises(RuntimeError, match="no statistics"):
            norm.normalize("action", ROWS)
        with pytest.raises(KeyError, match="action"):
            norm.set_stats({})
        with pytest.raises(ValueError, match="shape"):
            norm.set_stats({"action": compute_feature_stats(torch.zeros(2, 4))})
