"""AdamW parameter groups and the warm-up + cosine schedule."""

from __future__ import annotations

import io

import pytest
import torch

from dlam.training import WarmupCosine, make_loss, make_optimization, param_groups


class TestWarmupCosine:
    def test_shape(self):
        f = WarmupCosine(total_steps=110, warmup_steps=10, min_ratio=0.1)
        assert [f(s) for s in (0, 4, 9)] == pytest.approx([0.1, 0.5, 1.0])
        assert f(10) == pytest.approx(1.0)
        assert f(60) == pytest.approx(0.55)
        assert f(110) == pytest.approx(0.1) and f(500) == pytest.approx(0.1)
        assert WarmupCosine(10, 0, "constant")(7) == 1.0

    def test_errors(self):
        with pytest.raises(ValueError, match="expected one of"):
            WarmupCosine(10, 0, "linear")
        with pytest.raises(ValueError, match="min_lr_ratio"):
            WarmupCosine(10, 0, min_ratio=2.0)


class TestOptimization:
    def test_groups_and_state_round_trip(self, tiny_config):
        loss = make_loss(tiny_config, "dlam")
        groups = param_groups(loss, 1e-4)
        assert groups[0]["weight_decay"] == 1e-4 and groups[1]["weight_decay"] == 0.0
        assert any(p is loss.composition.rho_raw for p in groups[1]["params"])
        assert all(p.ndim >= 2 for p in groups[0]["params"])
        cfg = {"lr": 1e-3, "weight_decay": 1e-4, "warmup_steps": 4}
        optimizer, scheduler = make_optimization(loss, cfg, total_steps=20)
        assert scheduler.get_last_lr()[0] == pytest.approx(2.5e-4)
        for _ in range(6):
            optimizer.step()
            scheduler.step()
        buffer = io.BytesIO()
        torch.save({"o": optimizer.state_dict(), "s": scheduler.state_dict()}, buffer)
        buffer.seek(0)
        state = torch.load(buffer, weights_only=True)
        _, fresh = make_optimization(make_loss(tiny_config, "dlam"), cfg, total_steps=20)
        fresh.load_state_dict(state["s"])
        assert fresh.get_last_lr() == scheduler.get_last_lr()

    def test_unknown_option(self, tiny_config):
        with pytest.raises(ValueError, match=r"unknown optim options \['momentum'\]"):
            make_optimization(make_loss(tiny_config, "lam"), {"momentum": 0.9}, total_steps=2)
