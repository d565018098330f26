"""The examples run, and what they print holds: examples/torchrl_pipeline.py end to end."""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path
from types import ModuleType

import pytest
import torch

from dlam.keys import ACTION_CHUNK_KEY

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def load_example(name: str) -> ModuleType:
    spec = importlib.util.spec_from_file_location(name, EXAMPLES / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


pytestmark = pytest.mark.usefixtures("one_thread")


def chunk_steps(is_init: torch.Tensor, replan_every: int) -> list[int]:
    """The chunk step each action of one env should come from: steps since the env's latest
    reset, modulo ``replan_every``."""
    steps, since = [], 0
    for t, reset in enumerate(is_init.tolist()):
        since = 0 if reset or t == 0 else since + 1
        steps.append(since % replan_every)
    return steps


def test_torchrl_pipeline(capsys):
    example = load_example("torchrl_pipeline")
    lengths, horizon, replan_every, steps = (5, 7), 4, 3, 12
    result = example.main(
        lengths=lengths,
        frames_per_env=16,
        dlam_steps=8,
        flow_steps=3,
        horizon=horizon,
        replan_every=replan_every,
        rollout_steps=steps,
    )
    printed = capsys.readouterr().out
    assert "collected (2, 16) steps" in printed and "rollout (2, 12, 4)" in printed

    # pretraining: a finite objective that went down on the same batch
    assert all(math.isfinite(v) for v in result["dlam_losses"])
    before, after = result["dlam_fixed"]
    assert math.isfinite(before) and after < before
    # triplets of gap 2 inside episodes of 5 and 7 steps over 16 frames: 1 + 1 + 1 and 3 + 3
    assert result["triplets"] == 3 + 6
    # windows of 4 steps: as many as the triplets (spans of 4), fewer than the batch size 16
    assert result["latent_target"] == (9, horizon, 2, 8)
    assert all(math.isfinite(v) for v in result["flow_losses"])

    rollout = result["rollout"]
    assert rollout["action"].shape == (2, steps, 4)
    is_init = rollout["is_init"].squeeze(-1)
    resets = [torch.nonzero(flags).flatten().tolist() for flags in is_init]
    assert resets == [[0, 5, 10], [0, 7]]  # the envs reset at different steps
    chunks = rollout[ACTION_CHUNK_KEY]
    for env in range(2):
        expected = chunk_steps(is_init[env], replan_every)
        for t, step in enumerate(expected):
            # the action executed is step `step` of the chunk this env holds at `t`
            torch.testing.assert_close(rollout["action"][env, t], chunks[env, t, step])
            if t:
                # a chunk is kept until this env's own re-plan, and a re-plan draws a new one
                kept = torch.equal(chunks[env, t], chunks[env, t - 1])
                assert kept == (step > 0), f"env {env} step {t}"
