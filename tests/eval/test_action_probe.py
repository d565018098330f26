"""The closed-form ridge probe and its episode split."""

from __future__ import annotations

import pytest
import torch
from tensordict import TensorDict

from dlam.eval import WindowLatents, action_probe, fit_ridge, linear_probe, r2_score
from dlam.eval.action_probe import episode_split, ridge_path, select_ridge


def test_ridge_recovers_a_linear_map():
    x = torch.randn(400, 12)
    w, b = torch.randn(12, 3), torch.randn(3)
    weight, bias = fit_ridge(x, x @ w + b, ridge=1e-6)
    torch.testing.assert_close(weight.float(), w, atol=1e-4, rtol=1e-4)
    torch.testing.assert_close(bias.float(), b, atol=1e-4, rtol=1e-4)


def test_r2():
    y = torch.tensor([[1.0, 5.0], [2.0, 5.0], [3.0, 5.0]])
    r2 = r2_score(y, y)
    assert r2[0] == 1.0 and torch.isnan(r2[1])  # a constant target has no R²
    assert r2_score(torch.full((3, 1), 2.0), y[:, :1]).item() == pytest.approx(0.0)


def test_episode_split_keeps_episodes_whole():
    groups = torch.arange(10).repeat_interleave(3)
    train = episode_split(groups, train_fraction=0.3, seed=0)
    assert set(groups[train].tolist()).isdisjoint(groups[~train].tolist())
    assert groups[train].unique().numel() == 3
    with pytest.raises(ValueError, match="at least 2 episodes"):
        episode_split(torch.zeros(4, dtype=torch.long))


def test_linear_probe_on_held_out_episodes():
    x = torch.randn(300, 8)
    y = x[:, :2] * 3.0 - x[:, 2:4]
    out = linear_probe(x, y, torch.arange(300) // 10, ridge=1e-3)
    assert out["r2_mean"] > 0.999
    assert out["num_train"] + out["num_test"] == 300


def _windows(num_windows: int, targets: dict[str, torch.Tensor]) -> TensorDict:
    return TensorDict({"episode": torch.arange(num_windows) // 2, **targets}, [num_windows])


def test_action_probe_prefers_action_sum_and_skips_without():
    w, n, k, d = 40, 3, 2, 4
    loc = torch.randn(n, w, k, d)
    latents = WindowLatents([(i - 1, i) for i in range(1, n + 1)], loc, None)
    action = torch.einsum("nwkd,kda->wna", loc, torch.randn(k, d, 4))
    out = action_probe(
        latents, _windows(w, {"action_sum": action, "displacement": action[..., :2]}), ridge=1e-4
    )
    assert out["status"] == "ok" and out["target"] == "action_sum"
    assert len(out["r2_per_dim"]) == 4 and out["r2_mean"] > 0.999
    skipped = action_probe(latents, _windows(w, {}))
    assert skipped["status"] == "skipped" and "no actions" in skipped["note"]


def test_cross_validated_ridge():
    groups = torch.arange(200) // 10
    x = torch.randn(200, 6)
    clean = linear_probe(x, x @ torch.randn(6, 2), groups)  # ridge=None: cross-validated
    assert clean["ridge_selected"] and clean["ridge"] <= 1.0 and clean["r2_mean"] > 0.99
    assert select_ridge(x, torch.randn(200, 2), groups) >= 10.0  # noise: shrink hard


@pytest.mark.parametrize("num_samples", [30, 300])  # dual (N < F) and primal (N > F) paths
def test_ridge_path_matches_the_normal_equations(num_samples):
    x, y = torch.randn(num_samples, 60).double(), torch.randn(num_samples, 2).double()
    xs = (x - x.mean(0)) / x.std(0, unbiased=False)
    for (weight, _), ridge in zip(ridge_path(x, y, [0.5, 5.0]), [0.5, 5.0], strict=True):
        w = torch.linalg.solve(
            xs.T @ xs + ridge * torch.eye(60, dtype=xs.dtype), xs.T @ (y - y.mean(0))
        )
        torch.testing.assert_close(weight * x.std(0, unbiased=False)[:, None], w)


@pytest.mark.parametrize("standardize", [False, torch.tensor([True, False, True, False])])
def test_ridge_path_scales_only_the_features_it_is_told_to(standardize):
    """Unscaled features enter the normal equations as they are (centred); masked ones divided by
    their std, the weights returned in the original units either way."""
    x = torch.randn(200, 4).double() * torch.tensor([1.0, 10.0, 0.1, 3.0]).double()
    y = torch.randn(200, 2).double()
    scale = torch.where(torch.as_tensor(standardize), x.std(0, unbiased=False), 1.0)
    xs = (x - x.mean(0)) / scale
    ((weight, bias),) = ridge_path(x, y, [2.0], standardize=standardize)
    w = torch.linalg.solve(xs.T @ xs + 2.0 * torch.eye(4, dtype=xs.dtype), xs.T @ (y - y.mean(0)))
    torch.testing.assert_close(weight * scale[:, None], w)
    torch.testing.assert_close(x @ weight + bias, xs @ w + y.mean(0))


def test_a_feature_still_on_the_fit_episodes_is_not_magnified_when_unscaled():
    """A feature that barely varies on the fit episodes (std 1e-4) and varies at full scale on the
    held-out ones: scaled by its std, it is magnified 10⁴× and its weight, fit to the target's
    noise, wrecks the held-out R²; left unscaled (or masked out of the scaling), the ridge keeps
    its weight small and the probe reads the signal."""
    g = torch.Generator().manual_seed(0)
    groups = torch.arange(400) // 20
    fit = episode_split(groups, seed=0)
    signal = torch.randn(400, 3, generator=g)
    still = torch.randn(400, 1, generator=g) * torch.where(fit, 1e-4, 1.0)[:, None]
    y = signal @ torch.randn(3, 2, generator=g) + 0.1 * torch.randn(400, 2, generator=g)
    x = torch.cat([signal, still], 1)
    assert linear_probe(x, y, groups, seed=0)["r2_mean"] < 0.0
    assert linear_probe(x, y, groups, seed=0, standardize=False)["r2_mean"] > 0.95
    mask = torch.tensor([True, True, True, False])
    assert linear_probe(x, y, groups, seed=0, standardize=mask)["r2_mean"] > 0.95
