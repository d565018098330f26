"""GaussianPosterior: the posterior as a ProbabilisticTensorDictSequential."""

import math

import pytest
import torch
from tensordict import TensorDict
from tensordict.nn import InteractionType, set_interaction_type

from dlam.keys import PIXELS_KEY, loc_key, log_prob_key, log_var_key, sample_key, scale_key
from dlam.modules import GaussianPosterior, TripletEncoder, build_model, posterior_distribution


def posterior_td(batch: int = 2, k: int = 2, d: int = 3) -> TensorDict:
    return TensorDict(
        {
            loc_key("ab"): torch.randn(batch, k, d),
            log_var_key("ab"): torch.empty(batch, k, d).uniform_(-3.0, 1.5),
        },
        [batch],
    )


class TestGaussianPosterior:
    def test_log_prob_is_the_gaussian_log_density(self):
        td = posterior_td()
        module = GaussianPosterior(return_log_prob=True)
        with set_interaction_type(InteractionType.RANDOM):
            out = module(td.clone())
        x, mu, ell = out[sample_key("ab")], td[loc_key("ab")], td[log_var_key("ab")]
        by_hand = -0.5 * (x - mu).pow(2) / ell.exp() - 0.5 * ell - 0.5 * math.log(2 * math.pi)
        torch.testing.assert_close(out[log_prob_key("ab")], by_hand)
        torch.testing.assert_close(module.get_dist(td).log_prob(x), by_hand)
        torch.testing.assert_close(out[scale_key("ab")], (0.5 * ell).exp())

    def test_random_draws_have_the_posterior_mean_and_scale(self):
        torch.manual_seed(0)
        td = posterior_td(batch=1)
        many = td.expand(20000).clone()
        with set_interaction_type(InteractionType.RANDOM):
            draws = GaussianPosterior()(many)[sample_key("ab")]
        loc, scale = td[loc_key("ab")][0], (0.5 * td[log_var_key("ab")][0]).exp()
        # 20000 draws: the standard error of the mean is scale / 141, of the std scale / 200.
        torch.testing.assert_close(draws.mean(0), loc, atol=float(4 * scale.max() / 141), rtol=0)
        torch.testing.assert_close(draws.std(0), scale, rtol=0.03, atol=0)

    def test_deterministic_interaction_returns_the_mean(self):
        td = posterior_td()
        module = GaussianPosterior()
        out = module(td.clone())  # the default interaction type is DETERMINISTIC
        assert torch.equal(out[sample_key("ab")], td[loc_key("ab")])
        with set_interaction_type(InteractionType.DETERMINISTIC):
            out = module(td.clone())
        assert torch.equal(out[sample_key("ab")], td[loc_key("ab")])
        with set_interaction_type(InteractionType.RANDOM):
            out = module(td.clone())
        assert not torch.equal(out[sample_key("ab")], td[loc_key("ab")])

    def test_rsample_is_differentiable_through_the_encoder(self, tiny_config):
        encoder, _ = build_model(tiny_config, "dlam")
        module = GaussianPosterior(TripletEncoder(encoder), pair="ac")
        pixels = torch.randint(0, 256, (2, 3, 3, 16, 16), dtype=torch.uint8)
        with set_interaction_type(InteractionType.RANDOM):
            out = module(TensorDict({PIXELS_KEY: pixels}, [2]))
        out[sample_key("ac")].sum().backward()
        assert encoder.encoder.out.weight.grad is not None
        assert encoder.encoder.out.weight.grad.abs().sum() > 0
        loc, log_var = encoder(pixels[:, 0].float() / 255, pixels[:, 2].float() / 255)
        torch.testing.assert_close(out[loc_key("ac")], loc)
        torch.testing.assert_close(out[scale_key("ac")], (0.5 * log_var).exp())

    def test_fixed_sigma_has_unit_scale(self, tiny_config):
        encoder, _ = build_model(tiny_config, "dlam_mean_only")
        module = GaussianPosterior(TripletEncoder(encoder), mode="fixed_sigma")
        pixels = torch.randint(0, 256, (2, 3, 3, 16, 16), dtype=torch.uint8)
        out = module(TensorDict({PIXELS_KEY: pixels}, [2]))
        assert torch.equal(out[scale_key("ab")], torch.ones(2, 2, 4))
        assert torch.equal(out[sample_key("ab")], out[loc_key("ab")])

    def test_deterministic_head_is_a_point_mass(self):
        td = posterior_td()
        module = GaussianPosterior(mode="deterministic", return_log_prob=True)
        with set_interaction_type(InteractionType.RANDOM):
            out = module(td.clone())
        assert torch.equal(out[sample_key("ab")], td[loc_key("ab")])
        assert torch.equal(out[log_prob_key("ab")], torch.full((2, 2), math.inf))
        away = td[loc_key("ab")] + 0.5
        assert torch.equal(module.get_dist(td).log_prob(away), torch.full((2, 2), -math.inf))

    def test_unknown_mode_is_refused(self):
        with pytest.raises(ValueError, match="expected one of"):
            GaussianPosterior(mode="laplace")


class TestPosteriorDistribution:
    def test_head_distribution_matches_the_closed_form(self, tiny_config):
        encoder, _ = build_model(tiny_config, "dlam")
        loc, log_var = torch.randn(3, 2, 4), torch.randn(3, 2, 4).clamp(-10, 2)
        dist = encoder.head.distribution(loc, log_var)
        x = torch.randn(3, 2, 4)
        expected = torch.distributions.Normal(loc, (0.5 * log_var).exp()).log_prob(x)
        torch.testing.assert_close(dist.log_prob(x), expected)
        assert torch.equal(posterior_distribution(loc, log_var, mode="deterministic").mean, loc)
