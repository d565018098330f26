"""The demo's stage commands: the precision and thread settings reach the stages that use them."""

from __future__ import annotations

from pathlib import Path

from dlam.recipes.demo import demo_stages


def _stage(stages: list[list[str]], recipe: str) -> list[str]:
    (stage,) = [s for s in stages if s[0] == recipe]
    return stage[1:]


def test_precision_and_threads_reach_pretraining_and_evaluation() -> None:
    stages = demo_stages(
        Path("out"), steps=8, episodes=1, batch_size=2, precision="fp32", threads=1
    )
    assert [s[0] for s in stages] == [
        "dlam.recipes.collect",
        "dlam.recipes.pretrain",
        "dlam.recipes.evaluate",
    ]
    pretrain = _stage(stages, "dlam.recipes.pretrain")
    assert "trainer.precision=fp32" in pretrain and "trainer.num_threads=1" in pretrain
    assert "precision=fp32" in _stage(stages, "dlam.recipes.evaluate")
    assert not any("precision" in o for o in _stage(stages, "dlam.recipes.collect"))


def test_defaults_choose_from_the_hardware() -> None:
    stages = demo_stages(Path("out"), steps=8, episodes=1, batch_size=2)
    assert "trainer.precision=auto" in _stage(stages, "dlam.recipes.pretrain")
    assert "trainer.num_threads=null" in _stage(stages, "dlam.recipes.pretrain")
    assert "precision=auto" in _stage(stages, "dlam.recipes.evaluate")
