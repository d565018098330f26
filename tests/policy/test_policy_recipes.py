"""The policy recipes: train (joint, action-only, on-the-fly targets, resume, NaN guard, DDP) and
evaluate."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from dataclasses import fields
from pathlib import Path

import pytest
import torch
from hydra import compose, initialize_config_dir
from policy_helpers import LENGTHS, TINY, compose_train, save_pretrained

from dlam.eval import evaluate_policy
from dlam.objectives.flow_matching import FlowMatchingLoss
from dlam.precision import resolve_precision
from dlam.recipes import CONFIG_DIR
from dlam.recipes.label import label_dataset
from dlam.recipes.train_policy import run
from dlam.training import (
    CheckpointError,
    CheckpointManager,
    NonFiniteLossError,
    TrainerConfig,
    load_policy,
    load_pretrained,
    load_trainer_state,
    read_checkpoint_config,
    read_csv_scalars,
)
from dlam.training.checkpoint import weights_digest


def train_curves(output_dir: Path) -> dict[str, dict[int, float]]:
    """The ``train/*`` CSV curves of a run (timings under ``perf/`` differ run to run)."""
    curves = read_csv_scalars(output_dir, "logs")
    return {name: curve for name, curve in curves.items() if name.startswith("train/")}


class TestConfig:
    def test_trainer_group_with_the_policy_defaults(self):
        with initialize_config_dir(config_dir=CONFIG_DIR, version_base=None):
            cfg = compose("train_policy", overrides=["data_path=d"])
        assert set(cfg.trainer) == {f.name for f in fields(TrainerConfig)}
        assert cfg.trainer.keep_checkpoints == 3 and cfg.trainer.device == "cpu"
        assert cfg.trainer.steps == 20000 and cfg.trainer.batch_size == 32
        assert cfg.trainer.precision == "auto" and cfg.trainer.grad_clip == 1.0
        assert cfg.output_dir == "runs/policy/dlam-seed0"


class TestTrainPolicy:
    def test_joint_from_labels_records_the_encoder(self, tiny_dataset, pretrained_path, tmp_path):
        label_dataset(pretrained_path, tiny_dataset.path, precision="fp32", progress=False)
        summary = run(compose_train(tiny_dataset.path, tmp_path / "joint"))
        assert summary["step"] == 4
        loaded = load_policy(tmp_path / "joint")
        assert loaded.step == 4 and loaded.config.latent_views == ("corner2", "gripperPOV")
        assert loaded.encoder["variant"] == "dlam"
        assert loaded.encoder["path"] == str(pretrained_path)
        # what a later session's gather checks: the encoder's weights and the data read
        encoder = load_pretrained(pretrained_path)
        assert loaded.encoder["sha256"] == weights_digest(encoder.loss)
        assert loaded.data == {
            "path": str(tiny_dataset.path),
            "sha256": tiny_dataset.content_digest(),
        }
        curves = read_csv_scalars(tmp_path / "joint", "logs")
        assert {
            "train/loss_action",
            "train/loss_latent_corner2",
            "train/loss_latent_gripperPOV",
        } <= set(curves)

    def test_action_only_switch_and_resume(self, tiny_dataset, tmp_path):
        out = tmp_path / "action_only"
        run(compose_train(tiny_dataset.path, out, "policy=action_only"))
        straight = load_policy(out)
        assert straight.step == 4 and straight.config.latent_views == ()
        assert straight.encoder is None
        assert "train/loss_latent_corner2" not in read_csv_scalars(out, "logs")
        with pytest.raises(FileExistsError, match="resume=true"):
            run(compose_train(tiny_dataset.path, out, "policy=action_only"))
        # "kill" the run after its step-2 checkpoint, then resume: bit-identical weights
        checkpoints = out / "checkpoints"
        shutil.rmtree(checkpoints / "step_00000004")
        (checkpoints / "latest").write_text("step_00000002\n")
        run(compose_train(tiny_dataset.path, out, "policy=action_only", "resume=true"))
        resumed = load_policy(out)
        assert resumed.step == 4
        for (name, a), b in zip(
            resumed.actor.state_dict().items(), straight.actor.state_dict().values(), strict=True
        ):
            assert torch.equal(a, b), f"{name} differs after resume"

    def test_on_the_fly_encoder_targets(self, tiny_dataset, pretrained_path, tmp_path):
        out = tmp_path / "fly"
        run(
            compose_train(
                tiny_dataset.path,
                out,
                "latent_source=encoder",
                f"encoder_checkpoint={pretrained_path}",
                "views=[corner2]",
                "trainer.steps=2",
            )
        )
        assert load_policy(out).config.latent_views == ("corner2",)

    def test_checkpoint_config_json(self, tiny_dataset, tmp_path):
        summary = run(compose_train(tiny_dataset.path, tmp_path / "p", "policy=action_only"))
        _, saved = read_checkpoint_config(summary["checkpoint"])
        assert set(saved) == {
            "kind",
            "actor_config",
            "encoder",
            "replan_every",
            "config",
            "precision",
            "step",
            "normalization",
            "render",
            "data",
        }
        assert saved["data"]["sha256"] == tiny_dataset.content_digest()
        assert saved["normalization"]["mode"] == "mean_std"
        assert set(saved["normalization"]["features"]) == {"action", "state"}
        assert saved["normalization"]["features"]["action"]["count"] == sum(n - 1 for n in LENGTHS)
        assert saved["kind"] == "dlam-policy" and saved["step"] == 4 and saved["replan_every"] == 3
        assert saved["precision"] == resolve_precision("fp32", "cpu").describe()
        assert saved["config"]["trainer"]["keep_checkpoints"] == 3
        assert {"train/loss", "train/grad_norm", "train/lr"} <= set(train_curves(tmp_path / "p"))

    def test_pretraining_checkpoint_is_not_a_policy(self, pretrained_path):
        with pytest.raises(CheckpointError, match="not a policy checkpoint"):
            load_policy(pretrained_path)


class TestResume:
    # log_every=2: the step-3 checkpoint falls mid-interval (the meter state is resumed too)
    @pytest.mark.parametrize(
        ("latents", "log_every"),
        [("policy=action_only", 2), ("labels", 1), ("latent_source=encoder", 1)],
        ids=["action_only", "labels", "encoder"],
    )
    def test_resumed_curve_equals_uninterrupted(
        self, latents, log_every, tiny_dataset, pretrained_path, tmp_path
    ):
        extra = [latents] if latents.startswith("policy=") else []
        if latents == "labels":
            label_dataset(pretrained_path, tiny_dataset.path, precision="fp32", progress=False)
        elif latents.startswith("latent_source"):
            extra = [latents, f"encoder_checkpoint={pretrained_path}", "views=[corner2]"]
        common = [*extra, "trainer.steps=7", "trainer.checkpoint_every=3"]
        common.append(f"trainer.log_every={log_every}")
        run(compose_train(tiny_dataset.path, tmp_path / "full", *common))
        # stop after step 5 as a kill would: steps 4-5 are logged but not checkpointed
        cut = tmp_path / "cut"
        run(compose_train(tiny_dataset.path, cut, *common, "trainer.stop_after=5"))
        assert (cut / "checkpoints/latest").read_text().strip() == "step_00000003"
        assert max(train_curves(cut)["train/loss_action"]) == (5 if log_every == 1 else 4)
        run(compose_train(tiny_dataset.path, cut, *common, "resume=true"))
        full_curves, cut_curves = train_curves(tmp_path / "full"), train_curves(cut)
        assert full_curves.keys() == cut_curves.keys()
        for name, curve in full_curves.items():
            assert cut_curves[name] == curve, name  # bit-for-bit, every logged step
        full, resumed = load_policy(tmp_path / "full"), load_policy(cut)
        assert resumed.step == full.step == 7
        weights = resumed.actor.state_dict()
        for name, weight in full.actor.state_dict().items():
            assert torch.equal(weights[name], weight), name

    def test_resumes_a_checkpoint_of_the_former_policy_loop(self, tiny_dataset, tmp_path):
        """Before the shared loop, trainer.pt kept the sampler state under ``sampler`` and
        config.json had no ``step``: such a run still resumes to the uninterrupted weights."""
        common = ["policy=action_only", "trainer.checkpoint_every=2"]
        run(compose_train(tiny_dataset.path, tmp_path / "full", *common))
        cut = tmp_path / "cut"
        run(compose_train(tiny_dataset.path, cut, *common, "trainer.stop_after=2"))
        directory, description = read_checkpoint_config(cut)
        state = load_trainer_state(directory)
        state["sampler"] = state.pop("data")
        del description["step"]
        CheckpointManager(cut / "checkpoints").save(
            2,
            model=load_policy(cut).actor,
            trainer_state=state,
            config=description,
            variant="policy/action_only",
        )
        run(compose_train(tiny_dataset.path, cut, *common, "resume=true"))
        weights = load_policy(cut).actor.state_dict()
        for name, weight in load_policy(tmp_path / "full").actor.state_dict().items():
            assert torch.equal(weights[name], weight), name

    def test_changed_config_refuses_to_resume(self, tiny_dataset, tmp_path):
        common = ["policy=action_only", "trainer.stop_after=2"]
        run(compose_train(tiny_dataset.path, tmp_path, *common))
        with pytest.raises(CheckpointError, match=r"optim.*lr.*0\.001.*0\.5"):
            run(compose_train(tiny_dataset.path, tmp_path, *common, "optim.lr=0.5", "resume=true"))
        with pytest.raises(CheckpointError, match="policy"):
            run(
                compose_train(
                    tiny_dataset.path, tmp_path, *common, "policy.width=16", "resume=true"
                )
            )

    def test_resume_without_a_checkpoint_starts_fresh(self, tiny_dataset, tmp_path):
        summary = run(
            compose_train(tiny_dataset.path, tmp_path, "policy=action_only", "resume=true")
        )
        assert summary["step"] == 4 and load_policy(tmp_path).step == 4


class TestNanGuard:
    def test_stops_before_the_update(self, tiny_dataset, tmp_path, monkeypatch):
        forward = FlowMatchingLoss.forward
        seen = {"calls": 0}

        def poisoned(self, tensordict):
            out = forward(self, tensordict)
            seen["calls"] += 1
            if seen["calls"] == 3:
                seen["actor"] = self.actor
                seen["before"] = {k: v.clone() for k, v in self.actor.state_dict().items()}
                out.set("loss_action", out["loss_action"] * float("nan"))
            return out

        monkeypatch.setattr(FlowMatchingLoss, "forward", poisoned)
        with pytest.raises(NonFiniteLossError, match=r"step 3.*loss_action=nan.*before the update"):
            run(compose_train(tiny_dataset.path, tmp_path, "policy=action_only"))
        after = seen["actor"].state_dict()
        for name, weight in seen["before"].items():
            assert torch.equal(after[name], weight), name  # the poisoned step did not update
        assert (tmp_path / "checkpoints/latest").read_text().strip() == "step_00000002"
        assert load_policy(tmp_path).step == 2


def test_two_processes_train_a_policy(tiny_dataset, tmp_path):
    """torchrun with two gloo processes: each trains on its half of the global batch."""
    out = tmp_path / "ddp"
    cmd = [sys.executable, "-m", "torch.distributed.run", "--standalone", "--nproc_per_node", "2"]
    cmd += ["-m", "dlam.recipes.train_policy", *TINY, "policy=action_only", "trainer.steps=2"]
    cmd += [f"data_path={tiny_dataset.path}", f"output_dir={out}"]
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    result = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=240)
    assert result.returncode == 0, result.stderr[-3000:]
    loaded = load_policy(out)
    assert loaded.step == 2 and loaded.config.latent_views == ()
    assert set(train_curves(out)["train/loss_action"]) == {2}


def test_train_then_evaluate_on_reach(tmp_path):
    """Expert reach rollouts → labels → 10 joint training steps → 1 evaluation episode."""
    from dlam.data import collect_metaworld

    data = collect_metaworld(
        tmp_path / "mw",
        tasks=["reach"],
        episodes_per_task=1,
        cameras=["corner2"],
        resolution=16,
        max_episode_steps=20,
        heldout_fraction=0.0,
        progress=False,
    )
    pretrained = save_pretrained(tmp_path / "pretrain")
    label_dataset(pretrained, data, precision="fp32", progress=False)
    run(compose_train(data, tmp_path / "policy", "trainer.steps=10"))
    # the data come from the default corner2 pose: evaluate in it, under the alam protocol
    report = evaluate_policy(
        tmp_path / "policy",
        tmp_path / "eval",
        tasks=["reach"],
        episodes_per_task=1,
        max_episode_steps=20,
        num_videos=1,
        progress=False,
        env_preset="trained",
    )
    written = json.loads((tmp_path / "eval" / "results.json").read_text())
    assert written["tasks"]["reach"]["episodes"] == 1
    assert written["tasks"]["reach"]["errors"] == []
    assert written["protocol"] == "alam" and written["max_episode_steps"] == 20
    assert written["tiers"]["easy"]["tasks"] == ["reach"]
    assert (tmp_path / "eval" / "results.md").read_text().startswith("| Method |")
    assert report["videos"] and Path(report["videos"][0]).stat().st_size > 0
    # the default, auto, is recorded with what it chose on this CPU and why
    assert written["precision"] == resolve_precision("auto", "cpu").describe()
    assert written["compiled"] is False
    # the same evaluation with episodes in two worker processes, in fp32
    parallel = evaluate_policy(
        tmp_path / "policy",
        tmp_path / "eval2",
        tasks=["reach"],
        episodes_per_task=2,
        max_episode_steps=20,
        num_videos=1,
        num_workers=2,
        precision="fp32",
        progress=False,
        env_preset="trained",
    )
    assert parallel["precision"]["precision"] == "fp32"
    assert parallel["tasks"]["reach"]["episodes"] == 2
    assert parallel["tasks"]["reach"]["errors"] == []
    assert [Path(v).name for v in parallel["videos"]] == ["reach_ep0.mp4"]


def test_crashing_episode_is_a_recorded_failure(tmp_path, monkeypatch, tiny_dataset):
    import dlam.eval.policy_rollout as module

    run(compose_train(tiny_dataset.path, tmp_path / "p", "policy=action_only", "trainer.steps=1"))

    def explode(*args, **kwargs):
        raise FloatingPointError("mujoco: simulation unstable (QACC)")

    monkeypatch.setattr(module, "make_metaworld_env_from_preset", explode)
    report = evaluate_policy(
        tmp_path / "p",
        tmp_path / "eval",
        tasks=["reach"],
        episodes_per_task=2,
        num_videos=0,
        precision="fp32",
        progress=False,
        allow_render_mismatch=True,  # random frames: no render description
    )
    reach = report["tasks"]["reach"]
    assert reach["successes"] == 0 and reach["episodes"] == 2
    assert reach["errors"][0].startswith("episode 0: FloatingPointError: mujoco")
    torch.testing.assert_close(torch.tensor(report["average"]), torch.tensor(0.0))


def test_unknown_precision_is_refused(tmp_path, tiny_dataset):
    run(compose_train(tiny_dataset.path, tmp_path / "p", "policy=action_only", "trainer.steps=1"))
    with pytest.raises(
        ValueError, match=r"precision='fp16'; expected one of \('auto', 'bf16', 'fp32'\)"
    ):
        evaluate_policy(
            tmp_path / "p",
            tmp_path / "eval",
            tasks=["reach"],
            num_videos=0,
            precision="fp16",
            progress=False,
        )


def test_evaluating_an_unseen_task_is_refused(tmp_path, tiny_dataset):
    run(compose_train(tiny_dataset.path, tmp_path / "p", "policy=action_only", "trainer.steps=1"))
    refused = r"not trained on the instructions of tasks \['door-open'\]"
    with pytest.raises(ValueError, match=refused):
        evaluate_policy(
            tmp_path / "p", tmp_path / "eval", tasks=["door-open"], num_videos=0, progress=False
        )
