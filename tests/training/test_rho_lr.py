"""``optim.rho_lr_scale``: the composition's ρ parameter in a param group of its own."""

import pytest
import torch

from dlam.configs import load_yaml
from dlam.training import make_loss, make_optimization, make_scheduler, param_groups

CFG = {"lr": 1e-3, "weight_decay": 1e-4, "warmup_steps": 4, "min_lr_ratio": 0.1}


def _ids(groups):
    return [[id(p) for p in g["params"]] for g in groups]


def test_the_default_config_keeps_todays_groups(tiny_config):
    assert load_yaml("optim", "adamw")["rho_lr_scale"] == 1.0
    loss = make_loss(tiny_config, "dlam")
    # today's optimizer: AdamW over param_groups, under the same schedule
    reference = torch.optim.AdamW(param_groups(loss, 1e-4), lr=1e-3)
    make_scheduler(reference, total_steps=20, warmup_steps=4, min_lr_ratio=0.1)
    for cfg in (CFG, {**CFG, "rho_lr_scale": 1.0}, {**CFG, "rho_lr_scale": 1}):
        optimizer, _ = make_optimization(loss, cfg, total_steps=20)
        assert _ids(optimizer.param_groups) == _ids(reference.param_groups)
        assert optimizer.state_dict()["param_groups"] == reference.state_dict()["param_groups"]


@pytest.mark.parametrize("decay_1d", [False, True])
def test_scaled_group_follows_the_schedule(tiny_config, decay_1d):
    loss = make_loss(tiny_config, "dlam")
    rho = loss.composition.rho_raw
    cfg = {**CFG, "rho_lr_scale": 10.0, "decay_1d": decay_1d}
    optimizer, scheduler = make_optimization(loss, cfg, total_steps=20)
    *others, last = optimizer.param_groups
    assert last["params"] == [rho] and last["initial_lr"] == pytest.approx(1e-2)
    assert last["weight_decay"] == (1e-4 if decay_1d else 0.0)
    assert all(p is not rho for g in others for p in g["params"])
    # every trainable parameter once, in the same order as without the option
    flat = [id(p) for g in others for p in g["params"]]
    today = [id(p) for g in param_groups(loss, 1e-4, decay_1d=decay_1d) for p in g["params"]]
    assert flat == [i for i in today if i != id(rho)]
    for _ in range(12):  # warm-up, then into the cosine: the ratio holds
        lrs = scheduler.get_last_lr()
        assert lrs[-1] == pytest.approx(10 * lrs[0]) and lrs[:-1] == [lrs[0]] * len(others)
        optimizer.step()
        scheduler.step()
    assert scheduler.get_last_lr()[0] < 1e-3  # the schedule moved


def test_a_bigger_rate_moves_rho_further(tiny_config):
    moved = []
    for scale in (1.0, 10.0):
        torch.manual_seed(0)
        loss = make_loss(tiny_config, "dlam")
        optimizer, _ = make_optimization(
            loss, {"lr": 1e-3, "warmup_steps": 0, "rho_lr_scale": scale}, total_steps=5
        )
        loss.composition.rho_raw.grad = torch.tensor(1.0)
        optimizer.step()  # Adam's first step moves each parameter by its lr
        moved.append(loss.composition.rho_raw.detach().abs().item())
    assert moved[0] == pytest.approx(1e-3, rel=1e-3)
    assert moved[1] == pytest.approx(1e-2, rel=1e-3)


@pytest.mark.parametrize("variant", ["dlam_rho0", "lam"])
def test_refused_without_a_learned_rho(tiny_config, variant):
    loss = make_loss(tiny_config, variant)
    make_optimization(loss, {"rho_lr_scale": 1.0}, total_steps=2)  # the default is accepted
    with pytest.raises(ValueError, match="rho_raw"):
        make_optimization(loss, {"rho_lr_scale": 10.0}, total_steps=2)


def test_non_positive_scale_is_refused(tiny_config):
    with pytest.raises(ValueError, match="rho_lr_scale must be positive"):
        make_optimization(make_loss(tiny_config, "dlam"), {"rho_lr_scale": 0.0}, total_steps=2)
