"""The demo's stage commands (the preset, precision and threads reach the stages that use them)
and its closing line (used / not used against the 1 dB threshold)."""

from __future__ import annotations

from pathlib import Path

import pytest

from dlam.configs.presets import expand_preset
from dlam.recipes.demo import DEMO_PRESET, MIN_GAP_DB, demo_stages, summary_line


def _stage(stages: list[list[str]], recipe: str) -> list[str]:
    (stage,) = [s for s in stages if s[0] == recipe]
    return stage[1:]


def test_precision_threads_and_the_preset_reach_both_stages() -> None:
    stages = demo_stages(Path("out"), steps=8, batch_size=2, precision="fp32", threads=1)
    assert [s[0] for s in stages] == ["dlam.recipes.pretrain", "dlam.recipes.evaluate"]
    pretrain = _stage(stages, "dlam.recipes.pretrain")
    evaluate = _stage(stages, "dlam.recipes.evaluate")
    assert "trainer.precision=fp32" in pretrain and "trainer.num_threads=1" in pretrain
    assert "precision=fp32" in evaluate
    assert "checkpoint=out/pretrain" in evaluate
    for recipe, stage in (("pretrain", pretrain), ("evaluate", evaluate)):
        assert stage[0] == f"preset={DEMO_PRESET}"
        # the demo's own settings come after the preset's, so they win
        expanded = expand_preset(stage, recipe)
        assert expanded[-len(stage) + 1 :] == stage[1:]


def test_defaults_choose_from_the_hardware() -> None:
    stages = demo_stages(Path("out"), steps=8, batch_size=2)
    assert "trainer.precision=auto" in _stage(stages, "dlam.recipes.pretrain")
    assert "trainer.num_threads=null" in _stage(stages, "dlam.recipes.pretrain")
    assert "precision=auto" in _stage(stages, "dlam.recipes.evaluate")


def _metrics(zero: float, other: float) -> dict:
    return {
        "informativeness": {"gap_zero_db_mean": zero, "gap_shuffled_db_mean": other},
        "variance": {"sigma": {"mean": 1.0123}},
        "model": {"rho": -0.00042},
    }


@pytest.mark.parametrize(
    ("zero", "other", "used"),
    [(2.5, 1.0, True), (0.99, 3.0, False), (3.0, 0.2, False), (MIN_GAP_DB, MIN_GAP_DB, True)],
)
def test_summary_line_needs_both_gaps_over_the_threshold(zero, other, used) -> None:
    line, is_used = summary_line(_metrics(zero, other))
    assert is_used is used
    assert line.startswith("latent used" if used else "latent NOT used")
    assert f"{zero:+.2f} dB" in line and f"{other:+.2f} dB" in line
    assert "σ 1.012" in line and "ρ -0.0004" in line
