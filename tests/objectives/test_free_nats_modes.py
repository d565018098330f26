"""The three placements of the free-nats floor, against a hand-computed example."""

import math

import pytest
import torch
from tensordict import TensorDict

from dlam.keys import FORWARD_PAIRS, loc_key, log_var_key
from dlam.objectives import DLAMLoss, PriorLoss
from dlam.training import make_loss

# B = 2 examples, K = 2 tokens, d = 2 dimensions; free_nats = 1, so the per-token floor is 1/2
# and the per-dimension floor 1/4. With ℓ = 0 a dimension's KL is μ²/2.
LOC = torch.tensor(
    [
        [[1.0, 0.5], [0.2, 0.0]],  # KL [[0.5, 0.125], [0.02, k]]
        [[2.0, 1.0], [0.5, 1.0]],  # KL [[2.0, 0.5], [0.125, 0.5]]
    ]
)
LOG_VAR = torch.tensor([[[0.0, 0.0], [0.0, 0.1]], [[0.0, 0.0], [0.0, 0.0]]])
K_SMALL = 0.5 * (math.exp(0.1) - 1 - 0.1)  # the ℓ = 0.1 dimension's KL, below every floor
RAW = [0.645 + K_SMALL, 3.125]  # each example's KL summed over K·d

# Each example's floored KL, by hand:
#   total:     max(0.645 + k, 1) = 1;              max(3.125, 1) = 3.125
#   per_token: max(0.625, .5) + max(0.02 + k, .5) = 1.125;   max(2.5, .5) + max(0.625, .5) = 3.125
#   per_dim:   .5 + .25 + .25 + .25 = 1.25;        2 + .5 + .25 + .5 = 3.25
PER_EXAMPLE = {"total": [1.0, 3.125], "per_token": [1.125, 3.125], "per_dim": [1.25, 3.25]}
# Which dimensions pass the KL's gradient (1) and which are floored (0).
COUNTED = {
    "total": [[[0, 0], [0, 0]], [[1, 1], [1, 1]]],
    "per_token": [[[1, 1], [0, 0]], [[1, 1], [1, 1]]],
    "per_dim": [[[1, 0], [0, 0]], [[1, 1], [0, 1]]],
}


def _posteriors() -> tuple[TensorDict, list[torch.Tensor]]:
    td = TensorDict({}, [2])
    leaves = []
    for pair in FORWARD_PAIRS:
        loc = LOC.clone().requires_grad_()
        log_var = LOG_VAR.clone().requires_grad_()
        td[loc_key(pair)], td[log_var_key(pair)] = loc, log_var
        leaves += [loc, log_var]
    return td, leaves


@pytest.mark.parametrize("mode", ["total", "per_token", "per_dim"])
class TestFreeNatsModes:
    def test_value(self, mode):
        td, _ = _posteriors()
        out = PriorLoss(free_nats=1.0, free_nats_mode=mode, coef=0.5)(td)
        assert out["loss_prior"].item() == pytest.approx(0.5 * sum(PER_EXAMPLE[mode]) / 2)
        assert out["kl"].item() == pytest.approx(sum(RAW) / 2)  # the raw KL, before any floor
        td, _ = _posteriors()
        per_example = PriorLoss(free_nats=1.0, free_nats_mode=mode, reduction="none")(td)
        assert per_example["loss_prior"].tolist() == pytest.approx(PER_EXAMPLE[mode])

    def test_gradient_is_zero_exactly_where_floored(self, mode):
        td, leaves = _posteriors()
        PriorLoss(free_nats=1.0, free_nats_mode=mode)(td)["loss_prior"].backward()
        counted = torch.tensor(COUNTED[mode], dtype=torch.float32)
        n = len(FORWARD_PAIRS) * 2  # the mean over the pairs and the batch
        expected_loc = counted * LOC / n  # d(μ²/2)/dμ = μ
        expected_log_var = counted * 0.5 * (LOG_VAR.exp() - 1) / n  # d KL / dℓ = (e^ℓ − 1)/2
        for loc, log_var in zip(leaves[::2], leaves[1::2], strict=True):
            torch.testing.assert_close(loc.grad, expected_loc)
            torch.testing.assert_close(log_var.grad, expected_log_var)
            assert torch.all(loc.grad[counted == 0] == 0)
            assert torch.all(log_var.grad[counted == 0] == 0)
        # the ℓ = 0.1 dimension would pass a gradient if it were not floored
        assert 0.5 * (math.exp(0.1) - 1) > 0.05

    def test_no_floor_is_the_raw_kl(self, mode):
        td, _ = _posteriors()
        out = PriorLoss(free_nats=0.0, free_nats_mode=mode)(td)
        assert out["loss_prior"].item() == pytest.approx(sum(RAW) / 2)


def test_per_dim_floor_scales_with_k_and_d():
    # K = 4, d = 8 at zero KL: 32 floors of free_nats / 32 add up to free_nats.
    td = TensorDict({}, [3])
    for pair in FORWARD_PAIRS:
        td[loc_key(pair)] = torch.zeros(3, 4, 8)
        td[log_var_key(pair)] = torch.zeros(3, 4, 8)
    for mode in ("total", "per_token", "per_dim"):
        out = PriorLoss(free_nats=2.0, free_nats_mode=mode)(td)
        assert out["loss_prior"].item() == pytest.approx(2.0)


def test_unknown_mode_lists_the_modes():
    with pytest.raises(ValueError, match="per_dim"):
        PriorLoss(free_nats_mode="per_sample")


def test_dlam_loss_passes_the_mode(tiny_config):
    loss = make_loss(tiny_config, "dlam", free_nats_mode="per_dim")
    assert isinstance(loss, DLAMLoss) and loss.prior.free_nats_mode == "per_dim"
