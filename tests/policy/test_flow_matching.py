"""Flow-matching maths and FlowMatchingLoss: interpolant, Euler, pad masks, stream weights."""

from __future__ import annotations

import pytest
import torch
from tensordict import TensorDict
from torch import nn

from dlam.keys import ACTION_CHUNK_KEY, ACTION_IS_PAD_KEY, latent_target_key
from dlam.objectives import (
    FlowMatchingLoss,
    euler_integrate,
    flow_interpolate,
    flow_target_velocity,
    masked_flow_error,
    sample_flow_time,
)

B, H, A, K, D = 2, 3, 4, 2, 3


class TestFlowMaths:
    def test_interpolant_and_velocity(self):
        x, noise = torch.randn(B, H, A), torch.randn(B, H, A)
        tau = torch.tensor([0.25, 1.0])
        x_tau = flow_interpolate(x, noise, tau)
        torch.testing.assert_close(x_tau[0], 0.25 * noise[0] + 0.75 * x[0])
        torch.testing.assert_close(x_tau[1], noise[1])
        torch.testing.assert_close(flow_interpolate(x, noise, torch.zeros(B)), x)
        u = flow_target_velocity(x, noise)
        torch.testing.assert_close(u, noise - x)
        # the path is linear in tau with constant velocity u
        d = flow_interpolate(x, noise, tau + 0.1) - x_tau
        torch.testing.assert_close(d, 0.1 * u)

    def test_time_distribution(self):
        tau = sample_flow_time(50_000, generator=torch.Generator().manual_seed(0))
        assert tau.min() >= 0.001 and tau.max() <= 1.0
        # E[Beta(1.5, 1)] = 0.6, scaled into [0.001, 1]
        assert abs(tau.mean().item() - (0.001 + 0.999 * 0.6)) < 0.01
        again = sample_flow_time(50_000, generator=torch.Generator().manual_seed(0))
        torch.testing.assert_close(tau, again)

    def test_euler_recovers_linear_flow_exactly(self):
        x0, noise = torch.randn(B, H, A), torch.randn(B, H, A)

        def field(x, tau):  # the exact field of the straight path from noise to x0
            return (x - x0) / tau.view(-1, 1, 1)

        for steps in (1, 3, 10):
            torch.testing.assert_close(euler_integrate(field, noise, steps), x0)
        constant = euler_integrate(lambda x, tau: noise - x0, noise, 10)
        torch.testing.assert_close(constant, x0)

    def test_euler_goes_from_one_to_zero(self):
        seen = []
        euler_integrate(
            lambda x, tau: seen.append(tau[0].item()) or torch.zeros_like(x), torch.zeros(1, 1), 4
        )
        assert seen == pytest.approx([1.0, 0.75, 0.5, 0.25])

    def test_masked_error(self):
        pred, target = torch.zeros(1, 2, 2), torch.tensor([[[1.0, 3.0], [100.0, 100.0]]])
        pad = torch.tensor([[False, True]])
        assert masked_flow_error(pred, target, pad, "l1").item() == pytest.approx(2.0)
        assert masked_flow_error(pred, target, pad, "mse").item() == pytest.approx(5.0)
        assert masked_flow_error(pred, target, torch.ones(1, 2, dtype=torch.bool)).item() == 0.0
        with pytest.raises(ValueError, match="expected one of"):
            masked_flow_error(pred, target, pad, "huber")


class OracleActor(nn.Module):
    """Predicts the exact target velocity plus a known offset per stream (and a huge error on
    padded steps), recovering u = (x_τ − x) / τ from the targets it is given."""

    def __init__(self, batch: TensorDict, offsets: dict[str, float], views=("cam",)) -> None:
        super().__init__()
        self.latent_views = tuple(views)
        self.batch, self.offsets = batch, offsets
        self.weight = nn.Parameter(torch.zeros(()))

    def condition(self, td):
        return torch.zeros(td.shape[0], 1, 1)

    def normalize_targets(self, action, latents):
        return action, dict(latents)

    def _velocity(self, x_tau, x, tau, offset, pad):
        u = (x_tau - x) / tau.view(-1, *([1] * (x.ndim - 1)))
        wrong = pad.view(*pad.shape, *([1] * (x.ndim - 2))).float() * 1e4
        return u + offset + wrong + self.weight

    def velocity(self, condition, action, latents, tau):
        pad = self.batch[ACTION_IS_PAD_KEY]
        v_a = self._velocity(action, self.batch[ACTION_CHUNK_KEY], tau, self.offsets["action"], pad)
        v_l = {
            v: self._velocity(z, self.batch[latent_target_key(v)], tau, self.offsets[v], pad)
            for v, z in latents.items()
        }
        return v_a, v_l


def make_batch(views=("cam",)) -> TensorDict:
    pad = torch.tensor([[False, False, True], [False, True, True]])
    td = TensorDict({ACTION_CHUNK_KEY: torch.randn(B, H, A), ACTION_IS_PAD_KEY: pad}, [B])
    for v in views:
        td.set(latent_target_key(v), torch.randn(B, H, K, D))
    return td


class TestFlowMatchingLoss:
    @pytest.mark.parametrize(("error", "power"), [("l1", 1), ("mse", 2)])
    def test_hand_values_weights_and_pads(self, error, power):
        batch = make_batch()
        actor = OracleActor(batch, {"action": 0.5, "cam": -2.0})
        loss = FlowMatchingLoss(actor, action_coef=3.0, latent_coef=0.25, error=error)
        out = loss(batch)
        assert set(out.keys()) == {"loss_action", "loss_latent_cam", "fm_action", "fm_latent_cam"}
        # padded steps carry a 1e4 error: any leak would dominate these values
        assert out["fm_action"].item() == pytest.approx(0.5**power, rel=1e-3)
        assert out["fm_latent_cam"].item() == pytest.approx(2.0**power, rel=1e-3)
        assert out["loss_action"].item() == pytest.approx(3.0 * 0.5**power, rel=1e-3)
        assert out["loss_latent_cam"].item() == pytest.approx(0.25 * 2.0**power, rel=1e-3)
        assert out["loss_action"].requires_grad and not out["fm_action"].requires_grad

    def test_per_view_weights_and_errors(self):
        batch = make_batch(("a", "b"))
        actor = OracleActor(batch, {"action": 1.0, "a": 1.0, "b": 1.0}, views=("a", "b"))
        out = FlowMatchingLoss(actor, latent_coef={"a": 2.0, "b": 0.0})(batch)
        assert out["loss_latent_a"].item() == pytest.approx(2.0, rel=1e-3)
        assert out["loss_latent_b"].item() == 0.0
        with pytest.raises(ValueError, match="missing"):
            FlowMatchingLoss(actor, latent_coef={"a": 1.0})
        with pytest.raises(ValueError, match="expected one of"):
            FlowMatchingLoss(actor, error="huber")

    def test_action_only_reads_no_latents(self):
        batch = make_batch(())
        actor = OracleActor(batch, {"action": 0.5}, views=())
        loss = FlowMatchingLoss(actor)
        assert set(loss(batch).keys()) == {"loss_action", "fm_action"}
        assert loss.in_keys == [ACTION_CHUNK_KEY, ACTION_IS_PAD_KEY]

    def test_set_keys_and_missing_key_error(self):
        batch = make_batch()
        batch.rename_key_(latent_target_key("cam"), ("targets", "cam"))
        actor = OracleActor(make_batch(), {"action": 0.0, "cam": 0.0})
        loss = FlowMatchingLoss(actor)
        with pytest.raises(KeyError, match="latent_target"):
            loss(batch)
        loss.set_keys(latent_target="targets")
        assert loss.latent_key("cam") == ("targets", "cam")
        loss(batch)
