"""dlam.experiments.execute: one process per step, skip-if-done, resume, run_info, printouts."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import pytest
from experiment_fakes import BENCH, calls, fake_python

from dlam.experiments import StepFailed, child_environment, execute, load_experiment, plan

EXPERIMENT = """\
name: tiny
kind: pretrain
title: T
description: D
comparison: true
run:
  output: out
  env: {MUJOCO_GL: osmesa, OMP_NUM_THREADS: "4"}
  run_info: {steps: "3", variants: "{variants}"}
  collect: ["data.path=out/data"]
  pretrain: ["trainer.steps=3"]
  variants: [lam, dlam]
  compare: ["gap=2"]
"""


@pytest.fixture
def tiny(tmp_path: Path, monkeypatch):
    """The experiment, its plan and the fake interpreter, run from ``tmp_path``."""
    (tmp_path / "configs").mkdir()
    (tmp_path / "configs" / "tiny.yaml").write_text(EXPERIMENT)
    python, log = fake_python(tmp_path)
    monkeypatch.setenv("FAKE_LOG", str(log))
    monkeypatch.chdir(tmp_path)
    spec = load_experiment("tiny", tmp_path / "configs").run
    return spec, plan(spec, cpu_kind="unused"), python, log


def test_every_command_runs_once_in_its_own_process_with_one_thread(tiny) -> None:
    spec, steps, python, log = tiny
    execute(spec, steps, python=python, log=lambda line: None)
    recorded = calls(log)
    assert [c["argv"] for c in recorded] == [["-m", s.module, *s.args] for s in steps[1:]]
    assert {c["threads"] for c in recorded} == {"1"}  # the spec's env does not win over it
    for directory in ("out/collect", "out/seed0/lam", "out/seed0/dlam", "out/seed0/compare"):
        assert (Path(directory) / "done").is_file()
        assert int((Path(directory) / "wall_s").read_text()) >= 0
    info = json.loads(Path("out/run_info.json").read_text())
    assert info["settings"] == {"steps": "3", "variants": "lam dlam"}
    assert info["threads"] == 1
    assert {"started", "commit", "dirty", "hardware", "torch", "precision"} <= info.keys()


def test_finished_steps_are_skipped_and_a_killed_run_resumes(tiny) -> None:
    spec, steps, python, log = tiny
    execute(spec, steps, python=python, log=lambda line: None)
    assert len(calls(log)) == 4
    execute(spec, steps, python=python, log=lambda line: None)
    assert len(calls(log)) == 4  # everything was done
    # a run killed mid-way: its folder holds checkpoints but no done
    (Path("out/seed0/dlam") / "done").unlink()
    (Path("out/seed0/compare") / "done").unlink()
    execute(spec, steps, python=python, log=lambda line: None)
    again = [c["argv"] for c in calls(log)[4:]]
    assert [a[1] for a in again] == ["dlam.recipes.pretrain", "dlam.recipes.compare"]
    assert again[0][-2:] == ["output_dir=out/seed0/dlam", "resume=true"]


def test_a_failing_command_stops_the_experiment_without_done(tiny, monkeypatch) -> None:
    spec, steps, python, log = tiny
    monkeypatch.setenv("FAKE_FAIL", "model=dlam")
    with pytest.raises(StepFailed, match="seed0/dlam: .* exited with 3"):
        execute(spec, steps, python=python, log=lambda line: None)
    assert [c["argv"][1] for c in calls(log)] == [
        "dlam.recipes.collect",
        "dlam.recipes.pretrain",
        "dlam.recipes.pretrain",
    ]
    assert (Path("out/seed0/lam") / "done").is_file()
    assert not (Path("out/seed0/dlam") / "done").exists()
    assert not Path("out/seed0/compare").exists()


def test_jobs_run_a_seeds_pretraining_side_by_side_and_the_compare_after(
    tiny, tmp_path: Path, monkeypatch
) -> None:
    spec, steps, python, log = tiny
    (tmp_path / "meet").mkdir()
    monkeypatch.setenv("FAKE_MEET", str(tmp_path / "meet"))
    lines: list[str] = []
    execute(spec, steps, python=python, log=lines.append, jobs=2)
    modules = [c["argv"][1] for c in calls(log)]
    # each pretraining run waited for the other one to start: they ran at the same time
    assert modules == [
        "dlam.recipes.collect",
        *["dlam.recipes.pretrain"] * 2,
        "dlam.recipes.compare",
    ]
    assert {c["threads"] for c in calls(log)} == {"1"}
    for variant in ("lam", "dlam"):
        run = Path("out/seed0") / variant
        assert (run / "done").is_file() and int((run / "wall_s").read_text()) >= 0
        assert (run / "output.log").read_text() == "met\n"
    assert not (Path("out/collect") / "output.log").exists()  # alone: its output is ours
    assert sum("finished" in line for line in lines) == 2


def test_one_job_runs_the_pretraining_one_after_the_other(tiny, tmp_path, monkeypatch) -> None:
    spec, steps, python, log = tiny
    (tmp_path / "meet").mkdir()
    monkeypatch.setenv("FAKE_MEET", str(tmp_path / "meet"))
    monkeypatch.setenv("FAKE_MEET_TIMEOUT", "0.5")
    with pytest.raises(StepFailed, match="seed0/lam: .* exited with 4"):
        execute(spec, steps, python=python, log=lambda line: None, jobs=1)


def test_a_failing_run_side_by_side_keeps_the_others_and_stops_after_them(
    tiny, tmp_path: Path, monkeypatch
) -> None:
    text = EXPERIMENT.replace("variants: [lam, dlam]", "variants: [lam, dlam, alam]")
    (tmp_path / "configs" / "tiny.yaml").write_text(text)
    spec = load_experiment("tiny", tmp_path / "configs").run
    _, _, python, log = tiny
    monkeypatch.setenv("FAKE_FAIL", "model=lam")
    with pytest.raises(StepFailed, match="seed0/lam: .* exited with 3"):
        execute(spec, plan(spec, cpu_kind="unused"), python=python, log=lambda line: None, jobs=2)
    started = [c["argv"][2] for c in calls(log) if c["argv"][1] == "dlam.recipes.pretrain"]
    # lam and dlam started together; alam, queued behind them, never started after the failure
    assert sorted(started) == ["model=dlam", "model=lam"]
    assert not (Path("out/seed0/lam") / "done").exists()
    assert (Path("out/seed0/dlam") / "done").is_file()  # started beside lam: it ran to its end
    assert not Path("out/seed0/alam").exists() and not Path("out/seed0/compare").exists()


def _clock(monkeypatch, *times: int) -> None:
    """The runner's clock reads ``times`` in turn."""
    ticks = iter(times)
    monkeypatch.setattr("dlam.experiments.runner._now", lambda: next(ticks))


@pytest.mark.parametrize("jobs", [1, 2])
def test_a_resumed_runs_wall_time_sums_its_launches(tiny, monkeypatch, jobs) -> None:
    spec, steps, python, _ = tiny
    pretraining = [s for s in steps if getattr(s, "part", None) == "pretrain"]
    monkeypatch.setenv("FAKE_FAIL", "model=dlam")
    # collect 0 -> 5; one job: lam 10 -> 20, dlam 21 -> 40 (fails); two: lam and dlam launched
    # at 10 and 11, ending at 20 and 40 in the order the runner sees them end
    _clock(monkeypatch, 0, 5, *((10, 11, 20, 40) if jobs == 2 else (10, 20, 21, 40)))
    with pytest.raises(StepFailed):
        execute(spec, steps, python=python, log=lambda line: None, jobs=jobs)
    dlam, lam = Path("out/seed0/dlam"), Path("out/seed0/lam")
    lam_s, failed_s = int((lam / "wall_s").read_text()), int((dlam / "wall_s_parts").read_text())
    if jobs == 1:
        assert (lam_s, failed_s) == (10, 19)
    else:
        assert {10 + lam_s, 11 + failed_s} == {20, 40}
    assert not (dlam / "launched").exists() and not (dlam / "wall_s").exists()
    monkeypatch.delenv("FAKE_FAIL")
    _clock(monkeypatch, 100, 130, 200, 203)  # dlam resumed 100 -> 130, compare 200 -> 203
    execute(spec, pretraining + steps[-1:], python=python, log=lambda line: None)
    assert int((dlam / "wall_s").read_text()) == failed_s + 30
    assert int((lam / "wall_s").read_text()) == lam_s  # done: not run again


def test_an_interrupted_launch_still_counts(tiny, monkeypatch) -> None:
    spec, steps, python, _ = tiny

    run = subprocess.run

    def interrupted(command, *args, **kwargs):
        if command[0] == python:  # the recipe, not run_info's git calls
            raise KeyboardInterrupt
        return run(command, *args, **kwargs)

    monkeypatch.setattr("dlam.experiments.runner.subprocess.run", interrupted)
    _clock(monkeypatch, 3, 10)
    with pytest.raises(KeyboardInterrupt):
        execute(spec, steps, python=python, log=lambda line: None)
    collect = Path("out/collect")
    assert (collect / "wall_s_parts").read_text() == "7\n"
    assert not (collect / "launched").exists() and not (collect / "done").exists()


def test_a_launch_that_ended_unseen_leaves_the_wall_time_unknown(tiny, monkeypatch) -> None:
    spec, steps, python, _ = tiny
    dlam = Path("out/seed0/dlam")
    dlam.mkdir(parents=True)
    (dlam / "launched").write_text("7\n")  # a runner killed while dlam ran
    _clock(monkeypatch, *range(0, 80, 10))
    execute(spec, steps, python=python, log=lambda line: None)
    assert (dlam / "done").is_file() and (dlam / "wall_s_unknown").is_file()
    assert not (dlam / "wall_s").exists()
    assert Path("out/seed0/lam/wall_s").read_text() == "10\n"


def test_jobs_must_be_positive(tiny) -> None:
    spec, steps, python, _ = tiny
    with pytest.raises(ValueError, match="jobs and threads must be at least 1, got 0 and 1"):
        execute(spec, steps, python=python, log=lambda line: None, jobs=0)
    with pytest.raises(ValueError, match="jobs and threads must be at least 1, got 1 and 0"):
        execute(spec, steps, python=python, log=lambda line: None, threads=0)


def test_threads_reach_every_command_and_the_run_info(tiny) -> None:
    spec, _, python, log = tiny
    execute(spec, plan(spec, cpu_kind="unused", threads=2), python=python, threads=2, log=print)
    recorded = calls(log)
    assert {c["threads"] for c in recorded} == {"2"}
    pretraining = [c["argv"] for c in recorded if c["argv"][1] == "dlam.recipes.pretrain"]
    assert len(pretraining) == 2
    assert all(a.count("trainer.num_threads=2") == 1 for a in pretraining)
    assert not any("trainer.num_threads=1" in a for a in pretraining)
    assert json.loads(Path("out/run_info.json").read_text())["threads"] == 2


def test_each_launched_run_records_its_own_provenance(tiny, monkeypatch) -> None:
    """Every command's folder gets this invocation's run_info; a resumed run keeps its first
    start and lists the commits of all its launches; a finished one is not touched."""
    from dlam.experiments import run_info

    spec, steps, python, _ = tiny
    lam, dlam = Path("out/seed0/lam"), Path("out/seed0/dlam")
    lam.mkdir(parents=True)
    earlier = {"started": "then", "commit": "aaaaaa1", "dirty": True, "settings": {}}
    (lam / "run_info.json").write_text(json.dumps(earlier))  # a launch killed at another commit
    dlam.mkdir(parents=True)
    (dlam / "done").touch()  # finished by an earlier invocation: skipped, no record written
    monkeypatch.setattr(run_info, "_shell", lambda c: "bbbbbb2" if "rev-parse" in c else "")
    execute(spec, steps, python=python, log=lambda line: None)
    resumed = json.loads((lam / "run_info.json").read_text())
    assert (resumed["commit"], resumed["started"], resumed["dirty"]) == (
        "aaaaaa1, bbbbbb2",
        "then",
        True,
    )
    assert resumed["settings"] == {"steps": "3", "variants": "lam dlam"}
    for directory in ("out/collect", "out/seed0/compare"):
        fresh = json.loads((Path(directory) / "run_info.json").read_text())
        assert (fresh["commit"], fresh["dirty"], fresh["threads"]) == ("bbbbbb2", False, 1)
        assert fresh["started"] != "then"
    assert not (dlam / "run_info.json").exists()


def test_an_experiment_continued_in_parts_keeps_its_start(tiny) -> None:
    spec, steps, python, _ = tiny
    info = Path("out/run_info.json")
    info.parent.mkdir()
    info.write_text(json.dumps({"started": "then", "settings": {"steps": "3", "variants": "x"}}))
    execute(spec, steps[:1], python=python, log=lambda line: None)
    now = json.loads(info.read_text())["started"]
    assert now != "then"  # other settings: another experiment's start is not kept
    info.write_text(json.dumps({**json.loads(info.read_text()), "started": "then"}))
    execute(spec, steps[:1], python=python, log=lambda line: None)
    assert json.loads(info.read_text())["started"] == "then"


def test_a_killed_runner_stops_its_run_and_records_the_launch(tmp_path, monkeypatch) -> None:
    import os
    import sys
    import time

    python, _ = fake_python(tmp_path)
    monkeypatch.setenv("FAKE_LOG", str(tmp_path / "calls.jsonl"))
    monkeypatch.setenv("FAKE_SLEEP", str(tmp_path / "pid"))
    monkeypatch.chdir(tmp_path)
    runner = subprocess.Popen(
        [sys.executable, "-m", "dlam.experiments", "metaworld_uncertainty_study"]
        + ["--only", "collect", "--python", python],
        stdout=subprocess.DEVNULL,
    )
    deadline = time.monotonic() + 60
    while not (tmp_path / "pid").is_file() or not (tmp_path / "pid").read_text():
        assert time.monotonic() < deadline and runner.poll() is None
        time.sleep(0.1)
    runner.terminate()  # SIGTERM, as kill sends
    assert runner.wait(timeout=30) == 128 + 15
    collect = Path("runs/results/metaworld_uncertainty_study/collect")
    assert (collect / "wall_s_parts").is_file() and not (collect / "launched").exists()
    assert not (collect / "done").exists()
    recipe = int((tmp_path / "pid").read_text())
    with pytest.raises(ProcessLookupError):  # the recipe was stopped with the runner
        os.kill(recipe, 0)


def test_the_command_line_refuses_more_threads_than_cores(tiny, monkeypatch, capsys) -> None:
    from dlam.experiments.__main__ import main

    monkeypatch.setattr("os.sched_getaffinity", lambda pid: {0, 1})
    with pytest.raises(SystemExit):
        main(["metaworld", "--jobs", "2", "--threads", "2", "--dry-run"])
    assert "--jobs 2 times --threads 2 exceeds the 2 CPU cores" in capsys.readouterr().err
    main(["synthetic", "--threads", "2", "--dry-run"])  # 1 x 2 fits
    printed = capsys.readouterr().out
    assert "trainer.num_threads=2" in printed and "trainer.num_threads=1" not in printed


def test_environment_defaults_yield_to_the_callers(tiny) -> None:
    spec, *_ = tiny
    env = child_environment(spec, {"MUJOCO_GL": "egl", "OMP_NUM_THREADS": "8"})
    assert env == {"MUJOCO_GL": "egl", "OMP_NUM_THREADS": "1", "PYTHONUNBUFFERED": "1"}
    assert child_environment(spec, {})["MUJOCO_GL"] == "osmesa"


def test_a_missing_finished_run_is_refused_before_anything_runs(
    tmp_path: Path, monkeypatch
) -> None:
    text = EXPERIMENT.replace(
        "  variants: [lam, dlam]\n", "  runs:\n    old: {path: elsewhere/dlam}\n"
    )
    (tmp_path / "tiny.yaml").write_text(text)
    python, log = fake_python(tmp_path)
    monkeypatch.setenv("FAKE_LOG", str(log))
    monkeypatch.chdir(tmp_path)
    spec = load_experiment("tiny", tmp_path).run
    with pytest.raises(StepFailed, match="elsewhere/dlam is not a finished run"):
        execute(spec, plan(spec, cpu_kind="unused"), python=python, log=lambda line: None)
    assert calls(log) == [] and not Path("out").exists()


def test_bench_printout_starts_with_its_command(tmp_path: Path, monkeypatch) -> None:
    (tmp_path / "bench.yaml").write_text(BENCH)
    python, log = fake_python(tmp_path)
    monkeypatch.setenv("FAKE_LOG", str(log))
    monkeypatch.chdir(tmp_path)
    spec = load_experiment("bench", tmp_path).run
    printed: list[str] = []
    execute(spec, plan(spec, cpu_kind="k"), python=python, log=printed.append)
    text = Path("runs/bench/k/one.txt").read_text()
    command = "python -m dlam.bench pretrain-step --threads 1 --steps 2"
    assert text == f"{command}\na printout line\nlast=pretrain-step\n"
    assert printed == ["last=pretrain-step", "last=policy"]


LINKED_POLICY = """\
name: linked
kind: policy
title: T
description: D
source: linked
run:
  output: out
  policies: [action_only]
  policy_train: ["trainer.steps=7"]
  policy_evaluate: ["suite=mt10"]
  policy_links: {seed0/action_only: base/seed0/action_only}
"""


def test_a_linked_policy_is_linked_and_its_evaluation_reused_after_both_checks(
    tmp_path: Path, monkeypatch
) -> None:
    """The training is linked once its saved config is the one this run would train with; the
    evaluation inside it is the finished one, its saved config checked by the evaluation recipe
    (the fake recipe files the undotted keys under groups, so the saved files need only the
    dotted ones)."""
    (tmp_path / "configs").mkdir()
    (tmp_path / "configs" / "linked.yaml").write_text(LINKED_POLICY)
    python, log = fake_python(tmp_path)
    monkeypatch.setenv("FAKE_LOG", str(log))
    monkeypatch.chdir(tmp_path)
    trainer = {"steps": "7", "seed": "0", "num_threads": "1", "checkpoint_every": "500"}
    saved = {"trainer": {**trainer, "progress": "false"}}
    for folder, config in (("base/seed0/action_only", saved), ("base/seed0/action_only/eval", {})):
        (Path(folder) / ".hydra").mkdir(parents=True)
        (Path(folder) / ".hydra" / "config.yaml").write_text(json.dumps(config))
        (Path(folder) / "done").touch()
    spec = load_experiment("linked", tmp_path / "configs").run
    lines: list[str] = []
    execute(spec, plan(spec, cpu_kind="unused"), python=python, log=lines.append)
    assert Path("out/seed0/action_only").is_symlink()
    assert [c["argv"][1] for c in calls(log)] == ["dlam.recipes.train_policy"] * 2 + [
        "dlam.recipes.evaluate_policy"
    ] * 2
    assert lines == [
        "[dlam-experiment] seed0/action_only/train: linked to base/seed0/action_only",
        "[dlam-experiment] seed0/action_only/eval: base/seed0/action_only/eval reused, its config "
        "checked",
    ]


TRANSFER = """\
name: transfer
kind: policy
title: T
description: D
source: transfer
encoder_benchmark: small
run:
  output: out
  run_info: {policies: "{policies}"}
  policies: [action_only, lam, dlam]
  pretrained: enc
  policy_data: data
  policy_train: ["data_path=data", "trainer.steps=7"]
  policy_evaluate: ["protocol=alam", "suite=mt10"]
  workers: 2
"""


def _spans(path: Path) -> dict[str, tuple[float, float]]:
    """``{folder: (start, end)}`` of the fake's timed calls (a labelling's labels, a training's or
    evaluation's output folder)."""
    spans = {}
    for line in path.read_text().splitlines():
        call = json.loads(line)
        values = dict(arg.partition("=")[::2] for arg in call["argv"][2:])
        spans[values.get("output_dir") or values["labels_path"]] = (call["start"], call["end"])
    return spans


def _transfer(
    tmp_path: Path,
    monkeypatch,
    jobs: int,
    seconds: float = 0.1,
    finished: tuple[str, ...] = ("lam", "dlam"),
) -> dict[str, tuple[float, float]]:
    """Run the transfer experiment with the fake, each timed call lasting ``seconds``, the
    encoders ``finished`` done."""
    (tmp_path / "configs").mkdir()
    (tmp_path / "configs" / "transfer.yaml").write_text(TRANSFER)
    python, log = fake_python(tmp_path)
    monkeypatch.setenv("FAKE_LOG", str(log))
    monkeypatch.setenv("FAKE_SPAN", str(tmp_path / "spans.jsonl"))
    monkeypatch.setenv("FAKE_SPAN_S", str(seconds))
    monkeypatch.chdir(tmp_path)
    for encoder in ("lam", "dlam"):  # the encoder runs the labellings read
        (tmp_path / "enc" / "seed0" / encoder).mkdir(parents=True)
        if encoder in finished:
            (tmp_path / "enc" / "seed0" / encoder / "done").touch()
    spec = load_experiment("transfer", tmp_path / "configs").run
    execute(spec, plan(spec, cpu_kind="unused"), python=python, log=lambda line: None, jobs=jobs)
    return _spans(tmp_path / "spans.jsonl")


def _overlap(a: tuple[float, float], b: tuple[float, float]) -> bool:
    return a[0] < b[1] and b[0] < a[1]


def test_jobs_pack_labels_trainings_and_evaluations_on_the_cores(tmp_path, monkeypatch) -> None:
    # a second per call: far longer than a process start, so the overlaps below are not luck
    spans = _transfer(tmp_path, monkeypatch, jobs=2, seconds=1.0)
    label = {p: spans[f"out/labels/{p}/latents"] for p in ("lam", "dlam")}
    train = {p: spans[f"out/seed0/{p}"] for p in ("action_only", "lam", "dlam")}
    evaluate = {p: spans[f"out/seed0/{p}/eval"] for p in ("action_only", "lam", "dlam")}
    assert len(spans) == 8
    # the two labellings side by side, each training after the labels it reads
    assert _overlap(label["lam"], label["dlam"])
    assert train["lam"][0] >= label["lam"][1] and train["dlam"][0] >= label["dlam"][1]
    # every evaluation after its training; with two workers it takes both cores: nothing beside it
    for p, span in evaluate.items():
        assert span[0] >= train[p][1]
        assert not any(_overlap(span, other) for other in spans.values() if other != span)
    # never more than two one-core commands at a time: at each start, at most one other runs
    for span in spans.values():
        assert sum(other[0] <= span[0] < other[1] for other in spans.values()) <= 2
    # two trainings ran side by side (the action-only one beside a latent one)
    assert _overlap(train["action_only"], train["lam"])


def test_one_job_runs_every_command_alone_in_plan_order(tmp_path, monkeypatch) -> None:
    spans = _transfer(tmp_path, monkeypatch, jobs=1, seconds=0.1)
    ordered = sorted(spans.values())
    assert all(a[1] <= b[0] for a, b in zip(ordered, ordered[1:], strict=False))
    assert [folder for folder, _ in sorted(spans.items(), key=lambda kv: kv[1])] == [
        "out/labels/lam/latents",
        "out/labels/dlam/latents",
        "out/seed0/action_only",
        "out/seed0/lam",
        "out/seed0/dlam",
        "out/seed0/action_only/eval",
        "out/seed0/lam/eval",
        "out/seed0/dlam/eval",
    ]


@pytest.mark.parametrize("jobs", [1, 2])
def test_a_labelling_refuses_an_encoder_still_training(tmp_path, monkeypatch, jobs) -> None:
    """An encoder run without done (still training, or stopped at a checkpoint) is not labelled:
    the labelling would read whatever checkpoint the run had reached."""
    with pytest.raises(StepFailed, match=r"labels/lam: enc/seed0/lam not a finished run"):
        _transfer(tmp_path, monkeypatch, jobs=jobs, finished=("dlam",))
    # labels/lam comes first in the plan: its refusal stops the experiment before any launch
    assert calls(tmp_path / "calls.jsonl") == []
    assert not (tmp_path / "out" / "labels" / "lam").exists()
