"""LIBERO policy evaluation: trials bookkeeping, the Table 2 layout, worker crashes and hangs,
clear errors, the recipe config, and one real LIBERO trial (needs the ``libero`` extra).

All but the last class run without LIBERO: the suites' instructions are monkeypatched and the
env is :class:`libero_fakes.FakeLiberoEnv` (built in spawned workers through a top-level
factory).
"""

from __future__ import annotations

import importlib.util
import json
import math
from pathlib import Path

import pytest
import torch
from hydra import compose, initialize_config_dir
from libero_fakes import FAKE_SUITES, fake_suite_tasks, make_fake_env, make_faulty_env
from policy_helpers import compose_train, write_libero_dataset

import dlam.eval.libero_benchmark as libero_benchmark_module
from dlam.eval.libero_benchmark import _step_limits, evaluate_libero_policy
from dlam.eval.libero_protocol import (
    LIBERO_TABLE_SUITES,
    REDUCED_TRIALS,
    get_libero_protocol,
    render_libero_table,
    resolve_trials,
    summarize_libero_results,
)
from dlam.eval.policy_protocol import TaskResult
from dlam.recipes import CONFIG_DIR
from dlam.recipes.evaluate_policy import run as run_evaluation
from dlam.recipes.train_policy import run as train

ALL_FAKE_INSTRUCTIONS = [text for texts in FAKE_SUITES.values() for text in texts]


def _train_policy(root: Path, instructions) -> Path:
    data = write_libero_dataset(root / "data", instructions)
    train(compose_train(data.path, root / "policy", "policy=action_only", "trainer.steps=1"))
    return root / "policy"


@pytest.fixture(scope="module")
def libero_policy(tmp_path_factory) -> Path:
    """A 1-step action-only policy on both LIBERO cameras knowing every fake instruction."""
    torch.set_num_threads(1)
    return _train_policy(tmp_path_factory.mktemp("libero_policy"), ALL_FAKE_INSTRUCTIONS)


@pytest.fixture
def fake_suites(monkeypatch):
    monkeypatch.setattr(libero_benchmark_module, "libero_suite_tasks", fake_suite_tasks)


class TestLiberoProtocol:
    def test_trials(self):
        openpi, lerobot = get_libero_protocol("openpi"), get_libero_protocol("lerobot")
        assert resolve_trials("full", openpi) == 50 and resolve_trials("full", lerobot) == 10
        assert resolve_trials("reduced", openpi) == REDUCED_TRIALS == 3
        assert resolve_trials(7, openpi) == 7 and openpi.replan_every == 5
        for bad in (0, 51, True, "half"):
            with pytest.raises(ValueError, match="trials"):
                resolve_trials(bad, openpi)
        with pytest.raises(ValueError, match="valid"):
            get_libero_protocol("openvla")

    def test_step_limits(self):
        assert _step_limits("openpi", LIBERO_TABLE_SUITES, None) == {
            "libero_spatial": 220, "libero_object": 280, "libero_goal": 300, "libero_10": 520,
        }  # fmt: skip
        assert _step_limits("univla", ["libero_10"], None) == {"libero_10": 550}
        assert _step_limits("openpi", ["libero_goal"], 9) == {"libero_goal": 9}
        with pytest.raises(ValueError, match="no step limit for \\['libero_90'\\]"):
            _step_limits("univla", ["libero_90"], None)

    def test_table2_average_before_rounding(self):
        def result(key, wins, n=3):
            return TaskResult(key, [True] * wins + [False] * (n - wins))

        results = {
            "libero_spatial": [result("libero_spatial/0", 1), result("libero_spatial/1", 0)],
            "libero_object": [result("libero_object/0", 1)],
            "libero_goal": [result("libero_goal/0", 1)],
            "libero_10": [result("libero_10/0", 1)],
        }
        summary = summarize_libero_results(
            results, instructions={"libero_spatial/0": "put the bowl on the plate"}
        )
        means = (1 / 6, 1 / 3, 1 / 3, 1 / 3)
        expected = sum(means) / 4
        assert summary["suites"]["libero_spatial"] == {
            "mean": pytest.approx(1 / 6), "tasks": ["libero_spatial/0", "libero_spatial/1"],
        }  # fmt: skip
        assert summary["average"] == pytest.approx(expected)
        assert summary["task_mean"] == pytest.approx(4 / 15)  # not the headline number
        # averaging the rounded suite percentages (16.7, 33.3, 33.3, 33.3) would print 29.1
        rounded_first = sum(round(100 * m, 1) for m in means) / 4
        assert f"{rounded_first:.1f}" == "29.1" and f"{100 * expected:.1f}" == "29.2"
        entry = summary["tasks"]["libero_spatial/0"]
        assert entry["suite"] == "libero_spatial" and entry["episodes"] == 3
        assert entry["instruction"] == "put the bowl on the plate"
        table = render_libero_table(summary, name="x")
        assert table.startswith("| Method | Spatial | Object | Goal | Long | Avg |\n")
        assert "| x | 16.7 | 33.3 | 33.3 | 33.3 | 29.2 |" in table
        assert "| Task | Success (%) | Wilson 95 % | Trials | Crashed |" in table
        assert (
            "| libero_spatial/0: put the bowl on the plate | 33.3 | [6.1, 79.2] | 3 | 0 |" in table
        )
        assert "| libero_object/0 | 33.3 |" in table

    def test_suites_not_evaluated(self):
        summary = summarize_libero_results({"libero_90": [TaskResult("libero_90/4", [True])]})
        assert list(summary["suites"]) == [*LIBERO_TABLE_SUITES, "libero_90"]
        assert summary["suites"]["libero_goal"]["mean"] is None
        assert summary["average"] == 1.0
        table = render_libero_table(summary, name="x")
        assert table.startswith("| Method | Spatial | Object | Goal | Long | LIBERO-90 | Avg |")
        assert "| x | – | – | – | – | 100.0 | 100.0 |" in table
        assert math.isnan(summarize_libero_results({})["average"])


class TestEvaluateLibero:
    def test_bookkeeping(self, libero_policy, fake_suites, tmp_path):
        """4 suites x 3 tasks x 2 trials in this process: even init states succeed."""
        report = evaluate_libero_policy(
            libero_policy, tmp_path / "eval", trials=2, max_episode_steps=4, num_videos=2,
            num_workers=0, make_env=make_fake_env, precision="fp32", progress=False,
            allow_render_mismatch=True,  # random frames: no render description
        )  # fmt: skip
        written = json.loads((tmp_path / "eval" / "results.json").read_text())
        assert written == json.loads(json.dumps(report))
        assert written["benchmark"] == "libero" and written["protocol"] == "openpi"
        assert written["trials_per_task"] == 2 and written["init_states"] == [0, 1]
        assert written["max_episode_steps"] == dict.fromkeys(LIBERO_TABLE_SUITES, 4)
        assert written["num_steps_wait"] == 10 and written["seed"] == 7
        assert written["replan_every"] == 3  # openpi's 5, capped at the policy's horizon
        assert list(written["suites"]) == list(LIBERO_TABLE_SUITES)
        assert len(written["tasks"]) == 12
        for key, entry in written["tasks"].items():
            assert entry["per_episode"] == [True, False] and entry["errors"] == [], key
        assert written["tasks"]["libero_goal/2"]["instruction"] == "libero_goal task 2"
        assert written["average"] == pytest.approx(0.5)
        names = [Path(v).name for v in written["videos"]]
        assert names == ["libero_object_task0_trial0.mp4", "libero_spatial_task0_trial0.mp4"]
        markdown = (tmp_path / "eval" / "results.md").read_text()
        assert markdown.startswith("| Method | Spatial | Object | Goal | Long | Avg |\n")
        assert "| flow policy (action-only) | 50.0 | 50.0 | 50.0 | 50.0 | 50.0 |" in markdown
        assert "2 trials per task (init states 0-1)" in markdown

    def test_crashed_hung_and_raising_trials_are_recorded_failures(
        self, libero_policy, fake_suites, tmp_path
    ):
        """In a worker process: a crash and a hang cost their trial and the worker is replaced;
        a raising simulation is a failure with its reason."""
        report = evaluate_libero_policy(
            libero_policy, tmp_path / "eval", suites=["libero_spatial", "libero_object"],
            trials=2, max_episode_steps=4, num_videos=0, num_workers=1, episode_timeout_s=10,
            make_env=make_faulty_env, precision="fp32", progress=False,
            allow_render_mismatch=True,
        )  # fmt: skip
        tasks = report["tasks"]
        assert tasks["libero_spatial/0"]["per_episode"] == [True, False]
        assert tasks["libero_spatial/1"]["per_episode"] == [True, False]
        assert tasks["libero_spatial/1"]["errors"] == [
            "trial 1 (init state 1): worker crashed (exit code 3)"
        ]
        assert tasks["libero_spatial/2"]["per_episode"] == [False, False]
        assert tasks["libero_spatial/2"]["errors"] == [
            "trial 0 (init state 0): worker hung: killed after 10 s"
        ]
        assert tasks["libero_object/0"]["per_episode"] == [True, False]
        assert tasks["libero_object/0"]["errors"][0].startswith(
            "trial 1 (init state 1): FloatingPointError: mujoco"
        )
        # the trials after each fault ran normally (a fresh worker, a rebuilt env)
        assert tasks["libero_object/1"]["per_episode"] == [True, False]
        assert tasks["libero_object/2"]["errors"] == []

    def test_errors(self, libero_policy, fake_suites, tmp_path, monkeypatch):
        def evaluate(**kwargs):
            return evaluate_libero_policy(
                kwargs.pop("checkpoint", libero_policy), tmp_path / "eval", num_workers=0,
                make_env=make_fake_env, progress=False, **kwargs,
            )  # fmt: skip

        with pytest.raises(ValueError, match="libero_spatial.*libero_10"):
            evaluate(suites=["libero_long"])
        with pytest.raises(ValueError, match="unknown LIBERO protocol"):
            evaluate(protocol="openvla")
        with pytest.raises(ValueError, match="may not set \\['cameras'\\]"):
            evaluate(env_overrides={"cameras": ["agentview"]})
        with pytest.raises(ValueError, match="precision='fp16'"):
            evaluate(precision="fp16")
        with pytest.raises(ValueError, match="task_ids \\[3\\] are not in \\[0, 3\\)"):
            evaluate(task_ids=[3])
        known = {s: texts[:2] + ["an unseen instruction"] for s, texts in FAKE_SUITES.items()}
        monkeypatch.setattr(libero_benchmark_module, "libero_suite_tasks", lambda s: known[s])
        with pytest.raises(
            ValueError,
            match="not trained on the instructions of 4 LIBERO tasks"
            " \\(libero_spatial/2 'an unseen instruction'",
        ):
            evaluate()

    def test_policy_without_libero_views(self, tiny_dataset, fake_suites, tmp_path):
        train(compose_train(tiny_dataset.path, tmp_path / "mw", "policy=action_only",
                            "trainer.steps=1"))  # fmt: skip
        with pytest.raises(ValueError, match="reads views \\['corner2', 'gripperPOV'\\]"):
            evaluate_libero_policy(tmp_path / "mw", tmp_path / "eval", num_workers=0)

    def test_missing_extra_says_how_to_install(self, libero_policy, tmp_path, monkeypatch):
        find_spec = importlib.util.find_spec
        monkeypatch.setattr(
            importlib.util, "find_spec", lambda name, *a: None if name == "libero" else
            find_spec(name, *a),
        )  # fmt: skip
        with pytest.raises(ImportError, match="pip install -e"):
            evaluate_libero_policy(libero_policy, tmp_path / "eval", num_workers=0)


class TestRecipeConfig:
    def _compose(self, *overrides):
        with initialize_config_dir(config_dir=CONFIG_DIR, version_base=None):
            return compose("evaluate_policy", overrides=["checkpoint=c", *overrides])

    def test_benchmarks(self):
        metaworld = self._compose()
        assert metaworld.benchmark == "metaworld" and metaworld.protocol == "alam"
        assert metaworld.suite == "mt50" and metaworld.episodes_per_task is None
        assert metaworld.output_dir == "runs/evaluate_policy/alam-mt50"
        libero = self._compose("benchmark=libero", "trials=full", "num_workers=2")
        assert libero.protocol == "openpi" and list(libero.suites) == list(LIBERO_TABLE_SUITES)
        assert libero.trials == "full" and libero.num_workers == 2 and libero.task_ids is None
        assert libero.output_dir == "runs/evaluate_policy/libero-openpi-full"
        assert "suite" not in libero and "suites" not in metaworld

    def test_unknown_benchmark(self):
        with pytest.raises(ValueError, match="unknown benchmark 'robocasa'"):
            run_evaluation({"benchmark": "robocasa", "num_threads": None})


@pytest.mark.mujoco
def test_one_real_libero_trial(tmp_path, libero_extra):
    """libero_spatial task 0, init state 0: the wait, 3 policy steps, in one worker process."""
    from dlam.envs import libero_suite_tasks

    instruction = libero_suite_tasks("libero_spatial")[0]
    policy = _train_policy(tmp_path, [instruction])
    report = evaluate_libero_policy(
        policy, tmp_path / "eval", suites=["libero_spatial"], task_ids=[0], trials=1,
        max_episode_steps=3, num_videos=1, num_workers=1, precision="fp32", progress=False,
        env_overrides={"shadows": False, "reflections": False, "render_size": 64},
        allow_render_mismatch=True,
    )  # fmt: skip
    entry = report["tasks"]["libero_spatial/0"]
    assert entry["errors"] == [] and entry["per_episode"] == [False]
    assert entry["instruction"] == instruction
    assert report["env_overrides"] == {"shadows": False, "reflections": False, "render_size": 64}
    assert [Path(v).name for v in report["videos"]] == ["libero_spatial_task0_trial0.mp4"]
    assert Path(report["videos"][0]).stat().st_size > 0
