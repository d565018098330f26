"""The policy recipes: train (joint, action-only, on-the-fly targets, resume) and evaluate."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
import torch
from policy_helpers import compose_train, save_pretrained

from dlam.precision import resolve_precision
from dlam.recipes.evaluate_policy import evaluate_policy
from dlam.recipes.label import label_dataset
from dlam.recipes.train_policy import run
from dlam.training import CheckpointError, load_policy, read_csv_scalars


class TestTrainPolicy:
    def test_joint_from_labels_records_the_encoder(self, tiny_dataset, pretrained_path, tmp_path):
        label_dataset(pretrained_path, tiny_dataset.path, precision="fp32", progress=False)
        summary = run(compose_train(tiny_dataset.path, tmp_path / "joint"))
        assert summary["step"] == 4
        loaded = load_policy(tmp_path / "joint")
        assert loaded.step == 4 and loaded.config.latent_views == ("corner2", "gripperPOV")
        assert loaded.encoder["variant"] == "dlam"
        assert loaded.encoder["path"] == str(pretrained_path)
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

    def test_pretraining_checkpoint_is_not_a_policy(self, pretrained_path):
        with pytest.raises(CheckpointError, match="not a policy checkpoint"):
            load_policy(pretrained_path)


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
    report = evaluate_policy(
        tmp_path / "policy",
        tmp_path / "eval",
        tasks=["reach"],
        episodes_per_task=1,
        max_episode_steps=20,
        num_videos=1,
        progress=False,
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
