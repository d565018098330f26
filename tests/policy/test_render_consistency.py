"""Camera and render consistency between collection, the policy checkpoint and evaluation.

Real MuJoCo rendering at 16 px: one MetaWorld ``reach`` episode collected from MuJoCo's default
corner2 pose and one under ``data.env_preset=alam`` (corner2 moved), a 1-step action-only policy
trained on each, evaluated for 2 steps under the ``alam`` protocol.
"""

from __future__ import annotations

import json
from pathlib import Path
from types import SimpleNamespace

import metaworld
import pytest
import torch
import yaml
from hydra import compose, initialize_config_dir
from policy_helpers import compose_train

from dlam.data import EpisodeDatasetWriter, collect_metaworld, load_dataset
from dlam.data.format import render_differences
from dlam.envs.libero import libero_render_description
from dlam.eval import evaluate_policy
from dlam.eval.libero_benchmark import LiberoBenchmark
from dlam.eval.policy_benchmark import RenderMismatchError, check_render
from dlam.recipes import CONFIG_DIR
from dlam.recipes import collect as collect_recipe
from dlam.recipes.train_policy import run as train
from dlam.training import load_policy

pytestmark = pytest.mark.mujoco

RES = 16
STEPS = 6
#: The alam preset's corner2 position, read from its yaml (not through dlam's preset registry).
ALAM_CORNER2 = yaml.safe_load((Path(CONFIG_DIR) / "env" / "metaworld_alam.yaml").read_text())[
    "camera_positions"
]["corner2"]


def _mujoco_default_corner2() -> list[float]:
    """corner2's position in a MetaWorld model built by metaworld itself (no dlam code)."""
    env = metaworld.make_mt_envs("reach-v3", seed=0)
    model = env.unwrapped.model
    position = [float(v) for v in model.cam_pos[model.camera("corner2").id]]
    env.close()
    return position


def _collect(path: Path, **options) -> Path:
    return collect_metaworld(
        path,
        tasks=["reach"],
        episodes_per_task=1,
        cameras=["corner2"],
        resolution=RES,
        max_episode_steps=STEPS,
        heldout_fraction=0.0,
        progress=False,
        **options,
    )


@pytest.fixture(scope="module")
def policies(tmp_path_factory) -> dict[str, Path]:
    """``{"default": ..., "alam": ...}``: a dataset and a 1-step policy per collection preset."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    root = tmp_path_factory.mktemp("render")
    out = {}
    for preset in ("default", "alam"):
        data = _collect(root / f"data_{preset}", env_preset=preset)
        train(
            compose_train(data, root / f"policy_{preset}", "policy=action_only", "trainer.steps=1")
        )
        out[preset], out[f"{preset}_data"] = root / f"policy_{preset}", data
    torch.set_num_threads(threads)
    return out


def _evaluate(checkpoint: Path, out: Path, **kwargs) -> dict:
    return evaluate_policy(
        checkpoint,
        out,
        tasks=["reach"],
        episodes_per_task=1,
        max_episode_steps=2,
        num_videos=0,
        precision="fp32",
        progress=False,
        **kwargs,
    )


class TestCollection:
    def test_recorded_corner2_pose(self, policies):
        default = load_dataset(policies["default_data"]).metadata["render"]
        alam = load_dataset(policies["alam_data"]).metadata["render"]
        assert default["preset"] == "default" and alam["preset"] == "alam"
        assert default["cameras"]["corner2"]["position"] == pytest.approx(
            _mujoco_default_corner2(), abs=1e-9
        )
        assert alam["cameras"]["corner2"]["position"] == pytest.approx(ALAM_CORNER2, abs=1e-9)
        assert ALAM_CORNER2 != pytest.approx(default["cameras"]["corner2"]["position"])
        for render in (default, alam):
            corner2 = render["cameras"]["corner2"]
            assert corner2["flipped"] is True and corner2["resolution"] == [RES, RES]
            assert corner2["body"] == "world" and len(corner2["quaternion"]) == 4
            assert render["settings"] == {"shadows": False, "antialias": False}
        # the moved camera reaches the pixels: the first frames differ
        frames = [
            load_dataset(policies[k]).frames("corner2")[0] for k in ("default_data", "alam_data")
        ]
        assert (frames[0].float() - frames[1].float()).abs().mean() > 5

    def test_recipe_option_and_unknown_preset(self, tmp_path):
        """``data.env_preset=alam`` reaches the env factory as the preset's camera_positions."""
        built = []

        def make_env(task, **kwargs):
            built.append(kwargs)
            raise KeyboardInterrupt  # stop after the first env: only its arguments matter

        overrides = [f"data.path={tmp_path / 'mw'}", "data.tasks=[reach]", "progress=false"]
        with initialize_config_dir(config_dir=CONFIG_DIR, version_base=None):
            default = compose(config_name="collect", overrides=overrides)
            alam = compose(config_name="collect", overrides=[*overrides, "data.env_preset=alam"])
        assert default.data.env_preset == "default"
        with pytest.raises(KeyboardInterrupt):
            collect_recipe.run(alam, make_env=make_env)
        assert built[0]["camera_positions"] == {"corner2": ALAM_CORNER2}
        with pytest.raises(KeyboardInterrupt):
            collect_recipe.run(default, make_env=make_env)
        assert "camera_positions" not in built[1]
        with pytest.raises(ValueError, match="unknown MetaWorld preset 'nope'.*alam"):
            _collect(tmp_path / "x", env_preset="nope")

    def test_resume_with_another_pose_is_refused(self, tmp_path):
        render = {
            "simulator": "metaworld",
            "preset": "default",
            "cameras": {"corner2": {"position": [0.0, 1.0, 2.0], "flipped": True}},
            "settings": {"shadows": False},
        }
        writer = EpisodeDatasetWriter(tmp_path / "d", cameras=["corner2"], resolution=8, fps=10)
        writer.set_render(render)
        writer.abort()
        resumed = EpisodeDatasetWriter(
            tmp_path / "d", cameras=["corner2"], resolution=8, fps=10, resume=True
        )
        assert resumed.render == {**render, "task": None}
        resumed.set_render(render)  # the same: fine
        moved = json.loads(json.dumps(render))
        moved["cameras"]["corner2"]["position"] = [0.0, 1.0, 2.5]
        with pytest.raises(
            ValueError, match=r"cameras.corner2.position: recorded \[0.0, 1.0, 2.0\] vs this env"
        ):
            resumed.set_render(moved)
        with pytest.raises(ValueError, match=r"covers cameras \[\]; the dataset's"):
            resumed.set_render({**render, "cameras": {}})

    def test_another_scene_records_its_poses(self, tmp_path):
        """robosuite's PickPlaceCan scene places agentview elsewhere than Lift's: recorded per
        task; a task's own poses and every setting must stay."""
        lift = {
            "simulator": "robosuite",
            "preset": None,
            "cameras": {"agentview": {"position": [0.5, 0.0, 1.35], "orientation": "flip"}},
            "settings": {"shadows": False},
        }
        can = json.loads(json.dumps(lift))
        can["cameras"]["agentview"]["position"] = [1.0, 0.0, 1.75]
        writer = EpisodeDatasetWriter(tmp_path / "d", cameras=["agentview"], resolution=8, fps=10)
        writer.set_render(lift, task="Lift")
        writer.set_render(can, task="PickPlaceCan")
        writer.set_render(lift, task="Stack")  # the same as the first: nothing to add
        writer.set_render(can, task="PickPlaceCan")
        assert writer.render["task"] == "Lift" and writer.render["cameras"] == lift["cameras"]
        assert writer.render["task_poses"] == {
            "PickPlaceCan": {"agentview": {"position": [1.0, 0.0, 1.75]}}
        }
        with pytest.raises(ValueError, match=r"task 'Lift'.*agentview.position: recorded \[0.5"):
            writer.set_render(can, task="Lift")
        with pytest.raises(ValueError, match=r"agentview.position: recorded \[1.0, 0.0, 1.75\]"):
            writer.set_render(lift, task="PickPlaceCan")
        flipped = json.loads(json.dumps(can))
        flipped["cameras"]["agentview"]["orientation"] = "rotate180"
        with pytest.raises(ValueError, match="agentview.orientation: recorded 'flip' vs this env"):
            writer.set_render(flipped, task="Door")
        with pytest.raises(ValueError, match="settings.shadows"):
            writer.set_render({**lift, "settings": {"shadows": True}}, task="Door")


class TestCheckpoint:
    def test_policy_carries_its_data_render(self, policies):
        for preset in ("default", "alam"):
            loaded = load_policy(policies[preset])
            assert loaded.render == load_dataset(policies[f"{preset}_data"]).metadata["render"]


class TestEvaluation:
    def test_default_pose_refused_under_alam(self, policies, tmp_path):
        with pytest.raises(RenderMismatchError) as refused:
            _evaluate(policies["default"], tmp_path / "eval", protocol="alam")
        message = str(refused.value)
        assert "cameras.corner2.position: trained [" in message
        assert f"vs evaluation {ALAM_CORNER2}" in message
        assert "allow_render_mismatch=true" in message and "env_preset=trained" in message
        assert "data.env_preset=alam" in message
        assert "quaternion" not in message and "fovy" not in message  # only corner2 moved
        assert not (tmp_path / "eval" / "results.json").exists()

    def test_same_pose_runs(self, policies, tmp_path):
        report = _evaluate(policies["alam"], tmp_path / "eval", protocol="alam")
        written = json.loads((tmp_path / "eval" / "results.json").read_text())
        render = written["render"]
        assert render["mismatches"] == [] and render["mismatch_allowed"] is False
        # the training data, named by its digest (what a later session's gather compares)
        data = load_dataset(policies["alam_data"])
        assert written["data"] == {"path": str(data.path), "sha256": data.content_digest()}
        assert render["evaluated"]["cameras"]["corner2"]["position"] == pytest.approx(ALAM_CORNER2)
        assert (
            report["tasks"]["reach"]["episodes"] == 1 and report["tasks"]["reach"]["errors"] == []
        )

    def test_as_trained_keeps_the_protocol(self, policies, tmp_path):
        report = _evaluate(
            policies["default"], tmp_path / "eval", protocol="alam", env_preset="trained"
        )
        assert report["protocol"] == "alam" and report["replan_every"] == 3  # alam's 5, capped
        assert report["env_preset"] == "default" and report["protocol_env_preset"] == "alam"
        assert report["render"]["mismatches"] == []
        assert report["render"]["evaluated"]["cameras"]["corner2"]["position"] == pytest.approx(
            _mujoco_default_corner2()
        )

    def test_override_runs_and_records(self, policies, tmp_path):
        report = _evaluate(
            policies["default"], tmp_path / "eval", protocol="alam", allow_render_mismatch=True
        )
        written = json.loads((tmp_path / "eval" / "results.json").read_text())["render"]
        assert written["mismatch_allowed"] is True
        assert len(written["mismatches"]) == 1
        assert written["mismatches"][0].startswith("cameras.corner2.position: trained [")
        assert report["tasks"]["reach"]["episodes"] == 1

    def test_legacy_checkpoint(self, tiny_dataset, tmp_path):
        train(
            compose_train(
                tiny_dataset.path, tmp_path / "p", "policy=action_only", "trainer.steps=1"
            )
        )
        assert load_policy(tmp_path / "p").render is None
        with pytest.raises(RenderMismatchError) as refused:
            _evaluate(tmp_path / "p", tmp_path / "eval")
        message = str(refused.value)
        assert "carries no render description" in message and "Re-collect" in message
        assert "allow_render_mismatch=true" in message
        assert "env_preset=trained" not in message  # nothing recorded to evaluate as
        with pytest.raises(ValueError, match="records no MetaWorld env preset"):
            _evaluate(tmp_path / "p", tmp_path / "eval", env_preset="trained")
        report = _evaluate(tmp_path / "p", tmp_path / "eval", allow_render_mismatch=True)
        assert report["render"]["trained"] is None and report["render"]["mismatch_allowed"]

    def test_unknown_env_preset(self, policies, tmp_path):
        with pytest.raises(ValueError, match="env_preset='nope'; expected null.*'trained'.*alam"):
            _evaluate(policies["alam"], tmp_path / "eval", env_preset="nope")


class TestCompare:
    BASE = {
        "simulator": "metaworld",
        "preset": "alam",
        "cameras": {
            "corner2": {
                "position": [1.0, 2.0, 3.0],
                "fovy": 60.0,
                "flipped": True,
                "resolution": [16, 16],
            },
            "gripperPOV": {
                "position": [0.0, 0.0, 0.0],
                "fovy": 90.0,
                "flipped": False,
                "resolution": [16, 16],
            },
        },
        "settings": {"shadows": False},
    }

    def _changed(self, **edits):
        changed = json.loads(json.dumps(self.BASE))
        for path, value in edits.items():
            *parents, leaf = path.split("__")
            node = changed
            for parent in parents:
                node = node[parent]
            node[leaf] = value
        return changed

    def test_fields(self):
        views = ["corner2"]
        assert render_differences(self.BASE, self.BASE, views) == []
        assert render_differences(self.BASE, self._changed(preset="default"), views) == []
        assert (
            render_differences(
                self.BASE, self._changed(cameras__corner2__position=[1.0, 2.0, 3.0 + 1e-9]), views
            )
            == []
        )
        assert render_differences(
            self.BASE, self._changed(cameras__corner2__flipped=False), views
        ) == ["cameras.corner2.flipped: trained True vs evaluation False"]
        assert render_differences(self.BASE, self._changed(settings__shadows=True), views) == [
            "settings.shadows: trained False vs evaluation True"
        ]
        assert render_differences(self.BASE, self._changed(cameras__corner2__fovy=45.0), views) == [
            "cameras.corner2.fovy: trained 60.0 vs evaluation 45.0"
        ]
        # a camera the policy does not read is not compared; one the data lack is a difference
        moved = self._changed(cameras__gripperPOV__fovy=10.0)
        assert render_differences(self.BASE, moved, views) == []
        assert render_differences(self.BASE, moved, ["gripperPOV"]) == [
            "cameras.gripperPOV.fovy: trained 90.0 vs evaluation 10.0"
        ]
        lacking = self._changed()
        del lacking["cameras"]["gripperPOV"]
        assert render_differences(lacking, self.BASE, ["gripperPOV"])[0].startswith(
            "cameras.gripperPOV: trained '(not recorded)' vs evaluation {"
        )

    def test_check_render(self):
        flipped = self._changed(cameras__corner2__flipped=False)
        with pytest.raises(RenderMismatchError, match="corner2.flipped.*Collect them alike"):
            check_render(self.BASE, flipped, cameras=["corner2"], allow=False, checkpoint="c",
                         remedy="Collect them alike.")  # fmt: skip
        entry = check_render(self.BASE, flipped, cameras=["corner2"], allow=True, checkpoint="c")
        assert entry["mismatch_allowed"] is True and len(entry["mismatches"]) == 1


class TestLiberoDescription:
    """LIBERO's evaluation side is described from the preset's settings (no simulator)."""

    def _benchmark(self, protocol="openpi", overrides=None):
        return LiberoBenchmark(
            protocol=protocol, suites=["libero_object"], trials=1, task_ids=None,
            max_episode_steps=None, replan_every=None, env_overrides=overrides,
        )  # fmt: skip

    def test_default_data_under_openpi_is_refused(self):
        policy = SimpleNamespace(config=SimpleNamespace(views=("agentview",), image_size=64))
        trained = libero_render_description(
            ["agentview"], resolution=64, render_size=None, preset="default"
        )
        evaluated = self._benchmark().render_description(policy)
        lines = render_differences(trained, evaluated, ["agentview"])
        assert lines == [
            "settings.reflections: trained False vs evaluation True",
            "settings.render_size: trained [64, 64] vs evaluation [256, 256]",
            "settings.shadows: trained False vs evaluation True",
        ]
        matched = self._benchmark(
            overrides={"shadows": False, "reflections": False, "render_size": 64}
        ).render_description(policy)
        assert render_differences(trained, matched, ["agentview"]) == []
