"""AdamW parameter groups and the warm-up + cosine schedule."""

from __future__ import annotations

import io

import pytest
import torch

from dlam.training import (
    WarmupCosine,
    gradient_step,
    make_loss,
    make_optimization,
    param_groups,
)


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


class TestGradientStep:
    def test_one_sgd_update_and_its_norm(self):
        weight = torch.nn.Parameter(torch.tensor([3.0, -4.0]))
        optimizer = torch.optim.SGD([weight], lr=0.5)
        # loss = 0.5 |w|^2: gradient w = (3, -4), norm 5; SGD: w - 0.5 w
        grad_norm = gradient_step(0.5 * weight.square().sum(), optimizer)
        assert grad_norm.item() == pytest.approx(5.0)
        assert weight.detach().tolist() == pytest.approx([1.5, -2.0])

    def test_clip_scales_the_gradient_to_max_norm(self):
        weight = torch.nn.Parameter(torch.tensor([3.0, -4.0]))
        optimizer = torch.optim.SGD([weight], lr=1.0)
        grad_norm = gradient_step(0.5 * weight.square().sum(), optimizer, max_norm=1.0)
        assert grad_norm.item() == pytest.approx(5.0)  # reported before clipping
        assert weight.detach().tolist() == pytest.approx([3.0 - 0.6, -4.0 + 0.8], rel=1e-5)

    def test_raising_before_the_update_leaves_the_weights(self):
        weight = torch.nn.Parameter(torch.tensor([1.0, 2.0]))
        optimizer = torch.optim.AdamW([weight], lr=0.1)
        seen = []

        def refuse(grad_norm: torch.Tensor) -> None:
            seen.append(grad_norm.item())
            raise FloatingPointError("stop")

        with pytest.raises(FloatingPointError):
            gradient_step(weight.sum(), optimizer, before_update=refuse)
        assert seen == pytest.approx([2.0**0.5])
        assert weight.detach().tolist() == [1.0, 2.0]
        assert not optimizer.state  # AdamW never stepped


def test_optimizer_steps_happen_only_in_dlam_training():
    """Every ``<something optim…>.step()`` call of the package lives in dlam/training/."""
    import ast
    from pathlib import Path

    import dlam

    root = Path(dlam.__file__).parent
    calls = []
    for path in root.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if (
                isinstance(node, ast.Call)
                and isinstance(node.func, ast.Attribute)
                and node.func.attr == "step"
                and "optim" in ast.unparse(node.func.value).lower()
            ):
                calls.append(f"{path.relative_to(root)}:{node.lineno}")
    assert calls, "the search found no optimizer step at all: the test is broken"
    assert all(call.startswith("training/") for call in calls), calls
