"""The Trainer's NaN/Inf guard in policy training (a FlowMatchingLoss saving its actor, as
``train_policy`` builds it): a non-finite loss or gradient norm stops the run before that
step's update, on every step it checks."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import pytest
import torch
from policy_batches import actor_config, demonstrations
from tensordict import TensorDict

from dlam.keys import ACTION_CHUNK_KEY
from dlam.modules import FlowMatchingActor
from dlam.objectives import FlowMatchingLoss
from dlam.training import (
    POLICY_RESUME_MUST_MATCH,
    CheckpointManager,
    DistributedContext,
    NonFiniteLossError,
    Trainer,
    TrainerConfig,
    load_policy,
    policy_description,
)


class DemoStream:
    """The same four demonstrations every step; the action chunk is NaN at ``nan_step``."""

    def __init__(self, nan_step: int | None = None) -> None:
        self.batch = demonstrations()
        self.global_batch_size = self.batch.shape[0]
        self.nan_step, self.step = nan_step, 0

    def __next__(self) -> TensorDict:
        self.step += 1
        batch = self.batch.clone()
        if self.step == self.nan_step:
            batch[ACTION_CHUNK_KEY][0, 0, 0] = float("nan")
        return batch

    def state_dict(self) -> dict[str, Any]:
        return {"step": self.step}

    def load_state_dict(self, state: Mapping[str, Any]) -> None:
        self.step = int(state["step"])


def policy_trainer(root: Path, *, nan_step: int | None = None, **settings: Any) -> Trainer:
    """A policy Trainer over :class:`DemoStream` (1-step checkpoints), built from seed 0."""
    torch.manual_seed(0)
    config = actor_config(num_steps=2)
    actor = FlowMatchingActor(config)
    optimizer = torch.optim.Adam(actor.parameters(), lr=1e-2)
    scheduler = torch.optim.lr_scheduler.LambdaLR(optimizer, lambda step: 1.0)
    options = {"steps": 4, "batch_size": 4, "precision": "fp32", "progress": False}
    options.update({"log_every": 1, "checkpoint_every": 1, **settings})
    return Trainer(
        FlowMatchingLoss(actor),
        optimizer,
        scheduler,
        DemoStream(nan_step),
        config=TrainerConfig(**options),
        context=DistributedContext(),
        variant="policy/action_only",
        model=actor,
        checkpoints=CheckpointManager(root / "checkpoints"),
        description=policy_description(config, encoder=None, replan_every=2, config={}),
        resume_must_match=POLICY_RESUME_MUST_MATCH,
        name="train_policy",
    )


def weights(trainer: Trainer) -> dict[str, torch.Tensor]:
    return {k: v.clone() for k, v in trainer.model.state_dict().items()}


def adam_steps(trainer: Trainer) -> set[int]:
    return {int(state["step"]) for state in trainer.optimizer.state.values()}


@pytest.fixture(scope="module")
def after_two_steps(tmp_path_factory: pytest.TempPathFactory) -> dict[str, torch.Tensor]:
    """The actor's weights after two clean steps."""
    clean = policy_trainer(tmp_path_factory.mktemp("clean"), steps=2)
    clean.train()
    return weights(clean)


class TestPolicyNanGuard:
    def test_nan_in_the_batch_stops_before_the_update(self, tmp_path, after_two_steps):
        trainer = policy_trainer(tmp_path, nan_step=3)
        with pytest.raises(
            NonFiniteLossError, match=r"at step 3: .*loss_action=nan.*before the update of step 3"
        ):
            trainer.train()
        assert trainer.step == 2 and adam_steps(trainer) == {2}
        for name, weight in weights(trainer).items():
            assert torch.equal(weight, after_two_steps[name]), name
        assert trainer.checkpoints.latest().name == "step_00000002"
        saved = load_policy(tmp_path).actor.state_dict()
        for name, weight in after_two_steps.items():
            assert torch.equal(saved[name], weight), name

    def test_nan_gradient_of_a_finite_loss_stops_before_the_update(self, tmp_path, after_two_steps):
        trainer = policy_trainer(tmp_path)
        calls = {"n": 0}

        def poison(grad: torch.Tensor) -> torch.Tensor:
            calls["n"] += 1
            return grad * float("nan") if calls["n"] == 3 else grad

        trainer.model.action_out.weight.register_hook(poison)
        with pytest.raises(NonFiniteLossError, match=r"at step 3: grad_norm=nan"):
            trainer.train()
        assert trainer.step == 2 and adam_steps(trainer) == {2}
        for name, weight in weights(trainer).items():
            assert torch.equal(weight, after_two_steps[name]), name

    def test_an_unchecked_step_is_not_guarded_but_no_checkpoint_holds_it(self, tmp_path):
        """``nan_check_every`` 4: step 3 is neither checked, logged nor saved, so its NaN
        reaches the weights (the documented cost of a sparser guard); step 4 is checked and
        stops the run, and the step-2 checkpoint is what remains."""
        trainer = policy_trainer(
            tmp_path, nan_step=3, nan_check_every=4, log_every=4, checkpoint_every=2
        )
        with pytest.raises(NonFiniteLossError, match=r"at step 4: .*step_00000002"):
            trainer.train()
        assert trainer.step == 3
        assert any(not w.isfinite().all() for w in weights(trainer).values())
        assert trainer.checkpoints.latest().name == "step_00000002"
        assert all(w.isfinite().all() for w in load_policy(tmp_path).actor.state_dict().values())
