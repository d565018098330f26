import math

import pytest
import torch

from dlam.modules import compose_gaussians, compose_sequence, reverse_gaussian


class TestComposeGaussians:
    def test_hand_computed(self):
        loc, log_var = compose_gaussians(
            torch.tensor([1.0]),
            torch.tensor([0.0]),
            torch.tensor([3.0]),
            torch.tensor([math.log(4.0)]),
            0.5,
        )
        # mean (1 + 3) / sqrt(2); variance (1 + 4) / 2 + 0.5 * 1 * 2 = 3.5
        assert loc.item() == pytest.approx(4 / math.sqrt(2))
        assert log_var.item() == pytest.approx(math.log(3.5))

    @pytest.mark.parametrize("rho", [0.0, 0.6, -0.4])
    def test_matches_monte_carlo_of_correlated_pair(self, rho):
        gen = torch.Generator().manual_seed(1)
        mu_ab, mu_bc = torch.tensor(0.7), torch.tensor(-1.2)
        sd_ab, sd_bc = torch.tensor(0.5), torch.tensor(1.5)
        n = 400_000
        e1 = torch.randn(n, generator=gen)
        e2 = rho * e1 + math.sqrt(1 - rho**2) * torch.randn(n, generator=gen)
        z = ((mu_ab + sd_ab * e1) + (mu_bc + sd_bc * e2)) / math.sqrt(2)
        loc, log_var = compose_gaussians(
            mu_ab.view(1), (2 * sd_ab.log()).view(1), mu_bc.view(1), (2 * sd_bc.log()).view(1), rho
        )
        assert loc.item() == pytest.approx(z.mean().item(), abs=5e-3)
        assert log_var.exp().item() == pytest.approx(z.var().item(), rel=1e-2)

    def test_rho_zero_is_independent_propagation_and_keeps_unit_variance(self):
        zeros = torch.zeros(2, 3, 4)
        loc, log_var = compose_gaussians(zeros, zeros, zeros, zeros, 0.0)
        assert torch.equal(loc, zeros)
        torch.testing.assert_close(log_var, zeros)
        a, b = torch.randn(2, 3, 4), torch.randn(2, 3, 4)
        _, log_var = compose_gaussians(zeros, a, zeros, b, 0.0)
        torch.testing.assert_close(log_var.exp(), (a.exp() + b.exp()) / 2)

    def test_runs_in_float32_under_autocast(self):
        x = torch.randn(2, 3, 4, dtype=torch.bfloat16)
        with torch.autocast("cpu", dtype=torch.bfloat16):
            loc, log_var = compose_gaussians(x, x, x, x, 0.3)
        assert loc.dtype == log_var.dtype == torch.float32


class TestReverseGaussian:
    def test_negates_mean_keeps_variance(self):
        loc, log_var = torch.randn(2, 3, 4), torch.randn(2, 3, 4)
        r_loc, r_log_var = reverse_gaussian(loc, log_var)
        assert torch.equal(r_loc, -loc)
        assert torch.equal(r_log_var, log_var)

    def test_twice_is_identity(self):
        loc, log_var = torch.randn(2, 3, 4), torch.randn(2, 3, 4)
        twice = reverse_gaussian(*reverse_gaussian(loc, log_var))
        assert torch.equal(twice[0], loc) and torch.equal(twice[1], log_var)


class TestComposeSequence:
    def test_additive_is_the_sum(self):
        z = torch.randn(2, 5, 3, 4)
        loc, _ = compose_sequence(z, operator="additive")
        torch.testing.assert_close(loc, z.sum(1))

    def test_normalized_is_left_to_right_pairwise(self):
        z, lv = torch.randn(2, 3, 3, 4), torch.randn(2, 3, 3, 4)
        loc, log_var = compose_sequence(z, lv, operator="normalized", rho=0.2)
        step = compose_gaussians(z[:, 0], lv[:, 0], z[:, 1], lv[:, 1], 0.2)
        expected = compose_gaussians(*step, z[:, 2], lv[:, 2], 0.2)
        torch.testing.assert_close(loc, expected[0])
        torch.testing.assert_close(log_var, expected[1])
        # pairwise, not associative: ((z1 + z2)/√2 + z3)/√2 differs from the 1/√3 probe
        assert not torch.allclose(loc, z.sum(1) / math.sqrt(3))

    def test_unknown_operator(self):
        with pytest.raises(ValueError, match="operator"):
            compose_sequence(torch.randn(1, 2, 3, 4), operator="mul")
