"""The training loop on a toy loss module: exact resume, the NaN guard, refusals and hooks."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import pytest
import torch
from tensordict import TensorDict, TensorDictBase
from torch import nn
from torchrl.objectives import LossModule

from dlam.training import (
    TRAINER_RESUME_MUST_MATCH,
    BatchStream,
    CheckpointError,
    CheckpointManager,
    DistributedContext,
    NonFiniteLossError,
    Trainer,
    TrainerConfig,
    sum_loss_terms,
)

#: ``batch_size`` of :class:`RegressionStream`.
BATCH = 4


class Regression(LossModule):
    """``loss_mse`` of a linear fit of ``y`` from ``x`` plus an unprefixed diagnostic."""

    def __init__(self) -> None:
        super().__init__()
        self.net = nn.Linear(3, 1)

    def _forward_value_estimator_keys(self, **kwargs) -> None:
        pass

    def forward(self, tensordict: TensorDictBase) -> TensorDict:
        error = self.net(tensordict["x"]) - tensordict["y"]
        return TensorDict({"loss_mse": error.pow(2).mean(), "abs_error": error.abs().mean()})


class RegressionStream:
    """Random ``x`` ``[B, 3]`` and ``y = x.sum(-1)`` ``[B, 1]``; ``y`` is NaN at ``nan_step``."""

    global_batch_size = BATCH

    def __init__(self, seed: int = 0, nan_step: int | None = None) -> None:
        self.generator = torch.Generator().manual_seed(seed)
        self.nan_step = nan_step
        self.step = 0

    def __next__(self) -> TensorDict:
        self.step += 1
        x = torch.randn(BATCH, 3, generator=self.generator)
        y = x.sum(-1, keepdim=True)
        if self.step == self.nan_step:
            y = y * float("nan")
        return TensorDict({"x": x, "y": y}, batch_size=[BATCH])

    def state_dict(self) -> dict[str, Any]:
        return {"generator": self.generator.get_state(), "step": self.step}

    def load_state_dict(self, state: Mapping[str, Any]) -> None:
        self.generator.set_state(state["generator"])
        self.step = int(state["step"])


def make_trainer(
    root: Path, *, lr: float = 0.05, nan_step: int | None = None, cls=Trainer, **config: Any
) -> Trainer:
    torch.manual_seed(0)
    loss = Regression()
    optimizer = torch.optim.Adam(loss.parameters(), lr=lr)
    scheduler = torch.optim.lr_scheduler.LambdaLR(optimizer, lambda step: 1.0)
    settings = {"steps": 6, "batch_size": BATCH, "precision": "fp32", "progress": False}
    settings.update({"log_every": 2, "checkpoint_every": 2, **config})
    trainer_config = TrainerConfig(**settings)
    return cls(
        loss,
        optimizer,
        scheduler,
        RegressionStream(nan_step=nan_step),
        config=trainer_config,
        context=DistributedContext(),
        variant="toy",
        checkpoints=CheckpointManager(root / "checkpoints"),
        description={"config": {"optim": {"lr": lr}, "trainer": settings}},
        resume_must_match=("optim", *TRAINER_RESUME_MUST_MATCH),
    )


def weights(trainer: Trainer) -> dict[str, torch.Tensor]:
    return {k: v.clone() for k, v in trainer.model.state_dict().items()}


class TestTrainer:
    def test_stream_protocol(self):
        assert isinstance(RegressionStream(), BatchStream)

    def test_trains_logs_and_checkpoints(self, tmp_path):
        summary = make_trainer(tmp_path).train()
        assert summary.step == 6 and summary.checkpoint.name == "step_00000006"
        assert {"train/loss", "train/loss_mse", "train/abs_error", "train/grad_norm"} <= set(
            summary.metrics
        )
        assert summary.metrics["train/loss"] == pytest.approx(summary.metrics["train/loss_mse"])
        assert "perf/steps_per_s" in summary.metrics

    def test_resume_is_exact(self, tmp_path):
        full = make_trainer(tmp_path / "full")
        full_summary = full.train()
        # killed after step 3: the step-2 checkpoint holds a half-filled log interval
        make_trainer(tmp_path / "cut", stop_after=3).train()
        resumed = make_trainer(tmp_path / "cut")
        assert resumed.start(resume=True) == 2
        summary = resumed.train()
        assert summary.metrics.keys() == full_summary.metrics.keys()
        for name, value in full_summary.metrics.items():
            if name.startswith("train/"):
                assert summary.metrics[name] == value, name
        expected = weights(full)
        for name, weight in weights(resumed).items():
            assert torch.equal(weight, expected[name]), name

    def test_nan_guard_stops_before_the_update(self, tmp_path):
        before = make_trainer(tmp_path / "clean", steps=2, checkpoint_every=1)
        before.train()
        poisoned = make_trainer(tmp_path / "nan", nan_step=3, checkpoint_every=1)
        with pytest.raises(NonFiniteLossError, match=r"step 3: .*loss_mse=nan.*before the update"):
            poisoned.train()
        assert poisoned.step == 2
        expected = weights(before)
        for name, weight in weights(poisoned).items():
            assert torch.equal(weight, expected[name]), name
        assert poisoned.checkpoints.latest().name == "step_00000002"

    def test_start_refuses_to_overwrite(self, tmp_path):
        make_trainer(tmp_path).train()
        with pytest.raises(FileExistsError, match=r"already holds a run .*pass resume=true"):
            make_trainer(tmp_path).start(resume=False)

    def test_resume_refuses_a_changed_config(self, tmp_path):
        make_trainer(tmp_path, stop_after=2).train()
        with pytest.raises(CheckpointError, match=r"optim: checkpoint \{'lr': 0.05\} vs now"):
            make_trainer(tmp_path, lr=0.5).resume()
        with pytest.raises(CheckpointError, match="trainer.batch_size"):
            trainer = make_trainer(tmp_path)
            trainer.description["config"]["trainer"]["batch_size"] = 8
            trainer.resume()

    def test_resume_without_checkpoint_starts_fresh(self, tmp_path):
        assert make_trainer(tmp_path).start(resume=True) == 0

    def test_hooks(self, tmp_path):
        calls = []

        class Hooked(Trainer):
            def after_resume(self) -> None:
                calls.append(("resumed", self.step))

            def progress_postfix(self, metrics):
                calls.append(("postfix", sorted(metrics)[0]))
                return {}

        make_trainer(tmp_path, cls=Hooked, stop_after=2).train()
        make_trainer(tmp_path, cls=Hooked).start(resume=True)
        assert calls == [("postfix", "perf/steps_per_s"), ("resumed", 2)]


class TestSumLossTerms:
    def test_sums_only_loss_entries(self):
        losses = TensorDict({"loss_a": torch.tensor(1.0), "loss_b": torch.tensor(2.0), "m": 5.0})
        assert sum_loss_terms(losses).item() == 3.0

    def test_no_loss_entry(self):
        with pytest.raises(ValueError, match=r"no loss_\* entry; its keys: \['mse'\]"):
            sum_loss_terms(TensorDict({"mse": torch.tensor(1.0)}))
