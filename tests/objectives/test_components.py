import math

import pytest
import torch
from tensordict import TensorDict
from tensordict.nn import TensorDictSequential

from dlam.keys import loc_key, log_var_key, recon_key
from dlam.objectives import CompositionLoss, PriorLoss, ReconstructionLoss, ReversalLoss


def posteriors(batch=2, k=2, d=3, **fixed) -> TensorDict:
    td = TensorDict({}, [batch])
    for pair in ("ab", "bc", "ac", "ba"):
        td[loc_key(pair)] = torch.randn(batch, k, d)
        td[log_var_key(pair)] = torch.randn(batch, k, d) * 0.3
    for key, value in fixed.items():
        td[key] = value
    return td


class TestReconstructionLoss:
    def test_hand_computed(self):
        pixels = torch.zeros(1, 3, 1, 2, 2)
        pixels[:, 1] = 0.5
        pixels[:, 2] = 1.0
        td = TensorDict({"pixels": pixels}, [1])
        td[recon_key("ab")] = torch.full((1, 1, 2, 2), 0.25)  # error 0.25 -> 0.0625
        td[recon_key("bc")] = torch.full((1, 1, 2, 2), 1.0)  # error 0 -> 0
        td[recon_key("ac")] = torch.full((1, 1, 2, 2), 0.5)  # error 0.5 -> 0.25
        out = ReconstructionLoss(coef=2.0)(td)
        expected = (0.0625 + 0.0 + 0.25) / 3
        assert out["rec_mse"].item() == pytest.approx(expected)
        assert out["loss_rec"].item() == pytest.approx(2 * expected)

    def test_uint8_pixels_are_scaled(self):
        pixels = torch.full((1, 3, 1, 2, 2), 255, dtype=torch.uint8)
        td = TensorDict({"pixels": pixels}, [1])
        for pair in ("ab", "bc", "ac"):
            td[recon_key(pair)] = torch.ones(1, 1, 2, 2)
        assert ReconstructionLoss()(td)["rec_mse"].item() == 0.0

    def test_set_keys_and_missing_key(self):
        loss = ReconstructionLoss()
        loss.set_keys(pixels="frames")
        assert loss.tensor_keys.pixels == "frames"
        with pytest.raises(KeyError, match="frames"):
            loss(TensorDict({}, []))
        loss.set_keys(pixels=None)  # back to the default
        assert loss.tensor_keys.pixels == "pixels"
        with pytest.raises(ValueError, match="not an accepted"):
            loss.set_keys(image="x")


class TestPriorLoss:
    def test_hand_computed_kl_and_floor(self):
        loc = torch.tensor([[[1.0, 2.0]]])
        log_var = torch.tensor([[[0.0, math.log(2.0)]]])
        kl = 0.5 * (1 + 1 - 1 - 0) + 0.5 * (4 + 2 - 1 - math.log(2.0))
        td = TensorDict({}, [1])
        for pair in ("ab", "bc", "ac"):
            td[loc_key(pair)], td[log_var_key(pair)] = loc, log_var
        out = PriorLoss(free_nats=0.0, coef=0.5)(td)
        assert out["kl"].item() == pytest.approx(kl)
        assert out["loss_prior"].item() == pytest.approx(0.5 * kl)
        floored = PriorLoss(free_nats=10.0)(td)
        assert floored["loss_prior"].item() == pytest.approx(10.0)
        assert floored["kl"].item() == pytest.approx(kl)

    def test_floor_is_per_example_and_pair(self):
        td = TensorDict({}, [2])
        for pair in ("ab", "bc", "ac"):
            td[log_var_key(pair)] = torch.zeros(2, 1, 1)
        td[loc_key("ab")] = torch.tensor([[[2.0]], [[0.0]]])  # KL 2 and 0
        td[loc_key("bc")] = torch.zeros(2, 1, 1)
        td[loc_key("ac")] = torch.zeros(2, 1, 1)
        # floors of 1 everywhere except example 0 of ab (KL 2): mean of [2, 1, 1, 1, 1, 1]
        assert PriorLoss(free_nats=1.0)(td)["loss_prior"].item() == pytest.approx(7 / 6)

    def test_mean_only_prior_is_half_squared_norm(self):
        td = posteriors()
        for pair in ("ab", "bc", "ac"):
            td[log_var_key(pair)] = torch.zeros(2, 2, 3)
        expected = torch.stack(
            [0.5 * td[loc_key(p)].pow(2).sum((-1, -2)) for p in ("ab", "bc", "ac")]
        )
        out = PriorLoss(free_nats=0.0)(td)
        assert out["loss_prior"].item() == pytest.approx(expected.mean().item(), rel=1e-6)

    def test_per_token_floor(self):
        td = TensorDict({}, [1])
        for pair in ("ab", "bc", "ac"):
            td[log_var_key(pair)] = torch.zeros(1, 2, 1)
            td[loc_key(pair)] = torch.tensor([[[2.0], [0.0]]])  # token KLs 2 and 0
        assert PriorLoss(free_nats=1.0)(td)["loss_prior"].item() == pytest.approx(2.0)
        # per token: each floored at 1/2 -> 2 + 0.5
        per_token = PriorLoss(free_nats=1.0, free_nats_mode="per_token")(td)
        assert per_token["loss_prior"].item() == pytest.approx(2.5)


class TestCompositionLoss:
    def test_hand_computed_with_rho(self):
        loss = CompositionLoss(lambda_log_var=0.1, rho_max=0.9, coef=0.05)
        with torch.no_grad():
            loss.rho_raw.fill_(math.atanh(0.5 / 0.9))  # rho = 0.5
        assert loss.rho.item() == pytest.approx(0.5)
        td = TensorDict({}, [1])
        td[loc_key("ab")], td[log_var_key("ab")] = torch.tensor([[[1.0]]]), torch.tensor([[[0.0]]])
        td[loc_key("bc")] = torch.tensor([[[3.0]]])
        td[log_var_key("bc")] = torch.tensor([[[math.log(4.0)]]])
        td[loc_key("ac")], td[log_var_key("ac")] = torch.tensor([[[2.0]]]), torch.tensor([[[1.0]]])
        # composed: mean 4/sqrt(2), variance 3.5
        expected = (2 - 4 / math.sqrt(2)) ** 2 + 0.1 * (1 - math.log(3.5)) ** 2
        out = loss(td)
        assert out["comp_discrepancy"].item() == pytest.approx(expected, rel=1e-5)
        assert out["loss_comp"].item() == pytest.approx(0.05 * expected, rel=1e-5)
        assert out["rho"].item() == pytest.approx(0.5)

    def test_rho_zero_without_learning(self):
        loss = CompositionLoss(learn_rho=False)
        assert loss.rho.item() == 0.0
        assert not any(p is loss.rho_raw for p in loss.parameters())

    def test_gradient_reaches_rho(self):
        loss = CompositionLoss()
        loss(posteriors())["loss_comp"].backward()
        assert loss.rho_raw.grad is not None and loss.rho_raw.grad.abs() > 0

    def test_additive_operator(self):
        td = posteriors()
        td[loc_key("ac")] = td[loc_key("ab")] + td[loc_key("bc")]
        loss = CompositionLoss(operator="additive", learn_rho=False, lambda_log_var=0.0)
        assert loss(td)["comp_discrepancy"].item() == pytest.approx(0.0, abs=1e-12)
        td[loc_key("ac")] = td[loc_key("ac")] + 1.0
        assert loss(td)["comp_discrepancy"].item() == pytest.approx(1.0, rel=1e-6)

    def test_mismatched_shapes(self):
        td = posteriors()
        td[loc_key("bc")] = torch.randn(2, 3, 3)  # K differs
        td[log_var_key("bc")] = torch.randn(2, 3, 3)
        with pytest.raises(ValueError, match="mismatched"):
            CompositionLoss()(td)

    def test_bad_arguments(self):
        with pytest.raises(ValueError, match="rho_max"):
            CompositionLoss(rho_max=1.0)
        with pytest.raises(ValueError, match="additive"):
            CompositionLoss(operator="additive")


class TestReversalLoss:
    def test_exact_reversal_is_zero_and_hand_value(self):
        td = posteriors()
        td[loc_key("ba")] = -td[loc_key("ab")]
        td[log_var_key("ba")] = td[log_var_key("ab")]
        assert ReversalLoss()(td)["rev_discrepancy"].item() == pytest.approx(0.0, abs=1e-12)
        td[loc_key("ba")] = td[loc_key("ba")] + 2.0  # mean residual 4 everywhere
        td[log_var_key("ba")] = td[log_var_key("ba")] - 1.0  # log-var residual 1
        out = ReversalLoss(lambda_log_var=0.1, coef=0.5)(td)
        assert out["rev_discrepancy"].item() == pytest.approx(4.1, rel=1e-6)
        assert out["loss_rev"].item() == pytest.approx(2.05, rel=1e-6)


def test_components_compose_in_a_tensordict_sequential(tiny_config):
    from dlam.modules import TripletDecoder, TripletEncoder, build_model

    encoder, decoder = build_model(tiny_config, "dlam")
    model = TensorDictSequential(TripletEncoder(encoder), TripletDecoder(decoder))
    td = model(TensorDict({"pixels": torch.rand(2, 3, 3, 16, 16)}, [2]))
    out = TensorDict()
    for loss in (ReconstructionLoss(), PriorLoss(), CompositionLoss(), ReversalLoss()):
        out.update(loss(td))
    assert {"loss_rec", "loss_prior", "loss_comp", "loss_rev"} <= set(out.keys())


def test_change_weighted_reconstruction_hand_computed():
    pixels = torch.zeros(1, 3, 1, 1, 2)
    pixels[:, 1, 0, 0, 1] = 1.0  # b differs from a in pixel 1 only
    pixels[:, 2] = pixels[:, 1]  # c equals b
    td = TensorDict({"pixels": pixels}, [1])
    td[recon_key("ab")] = torch.tensor([[[[0.5, 0.5]]]])  # squared errors 0.25, 0.25
    td[recon_key("bc")] = torch.tensor([[[[0.0, 1.0]]]])  # 0, 0 (nothing changed b -> c)
    td[recon_key("ac")] = torch.tensor([[[[0.0, 0.0]]]])  # 0, 1 (pixel 1 changed a -> c)
    out = ReconstructionLoss(change_weight=3.0, change_threshold=0.5)(td)
    # weights: ab [1, 4], bc [1, 1], ac [1, 4]
    ab = (0.25 * 1 + 0.25 * 4) / 5
    ac = (0 * 1 + 1 * 4) / 5
    assert out["loss_rec"].item() == pytest.approx((ab + 0 + ac) / 3)
    assert out["rec_mse"].item() == pytest.approx((0.25 + 0 + 0.5) / 3)


class TestScaleInvariantRelations:
    """The ``scale_invariant`` departure: relation errors relative to the size of the means."""

    def test_reversal_hand_computed(self):
        td = TensorDict({}, [2])
        td[loc_key("ab")] = torch.tensor([[[1.0, 2.0]], [[0.0, 1.0]]])
        td[loc_key("ba")] = torch.tensor([[[-1.0, 0.0]], [[1.0, -1.0]]])
        for pair in ("ab", "ba"):
            td[log_var_key(pair)] = torch.zeros(2, 1, 2)
        td[log_var_key("ba")][0] = 1.0  # log-var residual 1 on example 0 only
        # reversed ba: [[1, 0]], [[-1, 1]]; squared errors 0 + 4 and 1 + 0 → 5
        # squared norms: ab 1 + 4 + 0 + 1 = 6, reversed ba 1 + 0 + 1 + 1 = 3 → ½ · 9 = 4.5
        # log-var term: mean over examples of (1, 0) = 0.5
        out = ReversalLoss(lambda_log_var=0.1, coef=0.5, scale_invariant=True)(td)
        assert out["loss_rev"].item() == pytest.approx(0.5 * (5 / 4.5 + 0.1 * 0.5), rel=1e-6)
        # the logged discrepancy stays the raw D: (4 + 0.1·1 + 1) / 2 per element mean
        assert out["rev_discrepancy"].item() == pytest.approx(((4 / 2 + 0.1) + 1 / 2) / 2)

    def test_shrinking_the_latent_does_not_help(self):
        td = posteriors()
        plain = ReversalLoss(lambda_log_var=0.0)
        invariant = ReversalLoss(lambda_log_var=0.0, scale_invariant=True)
        before = (plain(td)["loss_rev"].item(), invariant(td)["loss_rev"].item())
        for pair in ("ab", "ba"):
            td[loc_key(pair)] = 0.01 * td[loc_key(pair)]
        # the paper's D falls with the square of the scale; the invariant one does not move
        assert plain(td)["loss_rev"].item() == pytest.approx(1e-4 * before[0], rel=1e-4)
        assert invariant(td)["loss_rev"].item() == pytest.approx(before[1], rel=1e-4)

    def test_no_gradient_along_the_scale(self):
        """d/dc L(c·μ) at c = 1 is 0: the gradient is orthogonal to the means."""
        td = posteriors()
        scale = torch.ones((), requires_grad=True)
        for pair in ("ab", "bc", "ac"):
            td[loc_key(pair)] = scale * td[loc_key(pair)]
        CompositionLoss(scale_invariant=True)(td)["loss_comp"].backward()
        assert abs(scale.grad.item()) < 1e-5

    def test_additive_composition_exact_is_zero(self):
        td = posteriors()
        td[loc_key("ac")] = td[loc_key("ab")] + td[loc_key("bc")]
        loss = CompositionLoss(
            operator="additive", learn_rho=False, lambda_log_var=0.0, scale_invariant=True
        )
        assert loss(td)["loss_comp"].item() == pytest.approx(0.0, abs=1e-12)
