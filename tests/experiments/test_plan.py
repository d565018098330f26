"""dlam.experiments.plan: the steps of a run definition, written out by hand, and the dry run of
every committed experiment."""

from __future__ import annotations

import dataclasses
import importlib.util
from pathlib import Path

import pytest
from experiment_fakes import BENCH

from dlam.experiments import (
    Command,
    Link,
    Printout,
    Require,
    RunInfo,
    load_experiment,
    load_experiments,
    plan,
    select,
)
from dlam.experiments.__main__ import main

PRETRAIN = """\
name: small
kind: pretrain
title: T
description: D
comparison: true
vars:
  data: runs/small/data
run:
  output: runs/small
  env: {MUJOCO_GL: osmesa}
  run_info:
    steps: "20"
    seeds: "{seeds}"
    pretrain: "{pretrain}"
    evaluate: "{compare}"
    reuse: "{links}"
  collect: ["data.path=${vars.data}", "data.cameras=[corner2]"]
  pretrain: ["data.path=${vars.data}", "trainer.steps=20"]
  variants: [lam, dlam]
  run_overrides: ["trainer.checkpoint_every=5"]
  seeds: [0, 1]
  links:
    seed1/dlam: runs/other/seed1/dlam
  compare: ["data_path=${vars.data}", "gap=2"]
  compare_options: ["plots={first_seed}"]
"""

POLICY = """\
name: pol
kind: policy
title: T
description: D
source: pol
encoder_benchmark: small
run:
  output: runs/pol
  run_info: {policies: "{policies}"}
  policies: [action_only, dlam]
  pretrained: runs/small
  policy_data: runs/small/data
  trained_root: runs/trained
  policy_train: ["data_path=runs/small/data", "trainer.steps=7"]
  policy_evaluate: ["protocol=alam", "suite=mt10"]
  workers: 3
"""

PROBES = """\
name: probes
kind: pretrain
title: T
description: D
comparison: false
run:
  output: runs/probes
  pretrain: ["trainer.batch_size=4"]
  runs:
    early: {path: runs/synthetic/seed0/dlam}
    late:
      variant: dlam
      overrides: ["trainer.steps=9", "model_size.fusion=late"]
  compare: ["gap=4"]
  compare_options: ["plots=false"]
"""

ONE_THREAD_PRETRAIN = (
    "trainer.num_threads=1",
    "trainer.checkpoint_every=250",
    "trainer.log_every=50",
    "trainer.progress=false",
)


def _experiment(tmp_path: Path, text: str, name: str):
    (tmp_path / f"{name}.yaml").write_text(text)
    return load_experiment(name, tmp_path)


def _pretrain(variant: str, seed: int, directory: str) -> tuple[str, ...]:
    return (
        f"model={variant}",
        "data.path=runs/small/data",
        "trainer.steps=20",
        f"trainer.seed={seed}",
        *ONE_THREAD_PRETRAIN,
        "trainer.checkpoint_every=5",
        f"output_dir={directory}",
        "resume=true",
    )


def test_pretrain_experiment_plan(tmp_path: Path) -> None:
    steps = plan(_experiment(tmp_path, PRETRAIN, "small").run, cpu_kind="unused")
    expected = [
        RunInfo(
            "runs/small/run_info.json",
            {
                "steps": "20",
                "seeds": "0 1",
                "pretrain": "data.path=runs/small/data trainer.steps=20",
                "evaluate": "data_path=runs/small/data gap=2",
                "reuse": "seed1/dlam=runs/other/seed1/dlam",
            },
        ),
        Command(
            "collect",
            "collect",
            None,
            "dlam.recipes.collect",
            ("data.path=runs/small/data", "data.cameras=[corner2]", "progress=false"),
            "runs/small/collect",
        ),
        Command(
            "pretrain",
            "seed0/lam",
            "lam",
            "dlam.recipes.pretrain",
            _pretrain("lam", 0, "runs/small/seed0/lam"),
            "runs/small/seed0/lam",
        ),
        Command(
            "pretrain",
            "seed0/dlam",
            "dlam",
            "dlam.recipes.pretrain",
            _pretrain("dlam", 0, "runs/small/seed0/dlam"),
            "runs/small/seed0/dlam",
        ),
        Command(
            "compare",
            "seed0/compare",
            None,
            "dlam.recipes.compare",
            (
                "checkpoints=[runs/small/seed0/lam,runs/small/seed0/dlam]",
                "names=[lam,dlam]",
                "data_path=runs/small/data",
                "gap=2",
                "plots=true",
                "output_dir=runs/small/seed0/compare",
            ),
            "runs/small/seed0/compare",
            reads=("runs/small/seed0/lam", "runs/small/seed0/dlam"),
        ),
        Command(
            "pretrain",
            "seed1/lam",
            "lam",
            "dlam.recipes.pretrain",
            _pretrain("lam", 1, "runs/small/seed1/lam"),
            "runs/small/seed1/lam",
        ),
        Link(
            "seed1/dlam",
            "dlam",
            "runs/small/seed1/dlam",
            "runs/other/seed1/dlam",
            _pretrain("dlam", 1, "runs/small/seed1/dlam"),
        ),
        Command(
            "compare",
            "seed1/compare",
            None,
            "dlam.recipes.compare",
            (
                "checkpoints=[runs/small/seed1/lam,runs/small/seed1/dlam]",
                "names=[lam,dlam]",
                "data_path=runs/small/data",
                "gap=2",
                "plots=false",
                "output_dir=runs/small/seed1/compare",
            ),
            "runs/small/seed1/compare",
            reads=("runs/small/seed1/lam", "runs/small/seed1/dlam"),
        ),
    ]
    assert steps == expected


def test_policy_experiment_plan(tmp_path: Path) -> None:
    steps = plan(_experiment(tmp_path, POLICY, "pol").run, cpu_kind="unused")
    train_tail = (
        "data_path=runs/small/data",
        "trainer.steps=7",
        "trainer.seed=0",
        "trainer.num_threads=1",
        "trainer.checkpoint_every=500",
        "trainer.progress=false",
    )
    eval_tail = ("protocol=alam", "suite=mt10", "num_workers=3", "num_threads=1")
    expected = [
        RunInfo("runs/pol/run_info.json", {"policies": "action_only dlam"}),
        Command(
            "label",
            "labels/dlam",
            "dlam",
            "dlam.recipes.label",
            (
                "checkpoint=runs/small/seed0/dlam",
                "data_path=runs/small/data",
                "labels_path=runs/trained/labels/dlam/latents",
                "num_threads=1",
                "progress=false",
            ),
            "runs/trained/labels/dlam",
            requires=("runs/small/seed0/dlam",),
            reads=("runs/small/seed0/dlam",),
        ),
        Command(
            "train_policy",
            "seed0/action_only/train",
            "action_only",
            "dlam.recipes.train_policy",
            (
                "policy=action_only",
                *train_tail,
                "output_dir=runs/trained/seed0/action_only",
                "resume=true",
            ),
            "runs/trained/seed0/action_only",
        ),
        Command(
            "train_policy",
            "seed0/dlam/train",
            "dlam",
            "dlam.recipes.train_policy",
            (
                "policy=dlam",
                "policy.name=dlam",
                "labels_path=runs/trained/labels/dlam/latents",
                *train_tail,
                "output_dir=runs/trained/seed0/dlam",
                "resume=true",
            ),
            "runs/trained/seed0/dlam",
            reads=("runs/trained/labels/dlam",),
        ),
        Command(
            "evaluate_policy",
            "seed0/action_only/eval",
            "action_only",
            "dlam.recipes.evaluate_policy",
            (
                "checkpoint=runs/trained/seed0/action_only",
                *eval_tail,
                "progress=false",
                "num_videos=1",
                "output_dir=runs/pol/seed0/action_only/eval",
            ),
            "runs/pol/seed0/action_only/eval",
            reads=("runs/trained/seed0/action_only",),
            cores=3,
        ),
        Command(
            "evaluate_policy",
            "seed0/dlam/eval",
            "dlam",
            "dlam.recipes.evaluate_policy",
            (
                "checkpoint=runs/trained/seed0/dlam",
                *eval_tail,
                "progress=false",
                "num_videos=1",
                "output_dir=runs/pol/seed0/dlam/eval",
            ),
            "runs/pol/seed0/dlam/eval",
            reads=("runs/trained/seed0/dlam",),
            cores=3,
        ),
    ]
    assert steps == expected


def test_threads_reach_labels_and_trainings_but_not_evaluation_workers(tmp_path: Path) -> None:
    spec = _experiment(tmp_path, POLICY, "pol").run
    one, two = plan(spec, cpu_kind="unused"), plan(spec, cpu_kind="unused", threads=2)
    assert [s.name for s in two] == [s.name for s in one]
    for a, b in zip(one, two, strict=True):
        if a.part in ("label", "train_policy"):
            # the only difference: the thread option, in the same place
            swapped = tuple(w.replace("num_threads=1", "num_threads=2") for w in a.args)
            assert b.args == swapped and b.args != a.args
            assert (a.cores, b.cores) == (1, 2)
        else:
            assert b == a  # the evaluations' workers keep one thread each
    with pytest.raises(ValueError, match="threads must be at least 1"):
        plan(spec, cpu_kind="unused", threads=0)


def test_an_in_process_evaluation_keeps_one_core(tmp_path: Path) -> None:
    spec = dataclasses.replace(_experiment(tmp_path, POLICY, "pol").run, workers=0)
    evaluations = [s for s in plan(spec, cpu_kind="unused") if s.part == "evaluate_policy"]
    assert [s.cores for s in evaluations] == [1, 1]
    assert all("num_workers=0" in s.args for s in evaluations)


def test_a_run_in_place_is_required_and_compared_but_not_trained(tmp_path: Path) -> None:
    steps = plan(_experiment(tmp_path, PROBES, "probes").run, cpu_kind="unused")
    late = "runs/probes/seed0/late"
    assert steps == [
        Require("early", "runs/synthetic/seed0/dlam"),
        Command(
            "pretrain",
            "seed0/late",
            "late",
            "dlam.recipes.pretrain",
            (
                "model=dlam",
                "trainer.batch_size=4",
                "trainer.seed=0",
                *ONE_THREAD_PRETRAIN,
                "trainer.steps=9",
                "model_size.fusion=late",
                f"output_dir={late}",
                "resume=true",
            ),
            late,
        ),
        Command(
            "compare",
            "seed0/compare",
            None,
            "dlam.recipes.compare",
            (
                f"checkpoints=[runs/synthetic/seed0/dlam,{late}]",
                "names=[early,late]",
                "gap=4",
                "plots=false",
                "output_dir=runs/probes/seed0/compare",
            ),
            "runs/probes/seed0/compare",
            reads=("runs/synthetic/seed0/dlam", late),
        ),
    ]


def test_bench_printouts_go_to_the_cpu_kind_folder(tmp_path: Path) -> None:
    steps = plan(_experiment(tmp_path, BENCH, "bench").run, cpu_kind="avx9")
    assert steps == [
        Printout(
            "one", ("pretrain-step", "--threads", "1", "--steps", "2"), "runs/bench/avx9/one.txt"
        ),
        Printout("two", ("policy", "--repeats", "3"), "runs/bench/avx9/two.txt"),
    ]
    assert steps[0].first_line == "python -m dlam.bench pretrain-step --threads 1 --steps 2"


PRINTOUTS = """\
name: experts
kind: printouts
title: Experts
description: Made by `dlam-experiment experts`.
run:
  output: runs/experts
  printouts:
    lift: dlam.envs.robosuite_expert_success --task Lift --episodes 2
"""


def test_printouts_run_any_module_into_the_output_folder(tmp_path: Path) -> None:
    steps = plan(_experiment(tmp_path, PRINTOUTS, "experts").run, cpu_kind="unused")
    assert steps == [
        Printout(
            "lift",
            ("--task", "Lift", "--episodes", "2"),
            "runs/experts/lift.txt",
            part="printouts",
            module="dlam.envs.robosuite_expert_success",
        )
    ]
    assert steps[0].first_line == (
        "python -m dlam.envs.robosuite_expert_success --task Lift --episodes 2"
    )


def test_only_selects_by_part_name_or_run_and_keeps_run_info(tmp_path: Path) -> None:
    steps = plan(_experiment(tmp_path, PRETRAIN, "small").run, cpu_kind="unused")
    names = lambda only: [s.name for s in select(steps, only)]  # noqa: E731
    assert names(["dlam"]) == ["run_info", "seed0/dlam", "seed1/dlam"]
    assert names(["compare", "seed0/lam"]) == [
        "run_info",
        "seed0/lam",
        "seed0/compare",
        "seed1/compare",
    ]
    assert names(["pretrain"]) == ["run_info", "seed0/lam", "seed0/dlam", "seed1/lam", "seed1/dlam"]
    with pytest.raises(ValueError, match=r"\['alam'\] selects no step.*'collect'"):
        select(steps, ["alam"])


def test_seeds_override_follows_into_run_info(tmp_path: Path) -> None:
    (tmp_path / "small.yaml").write_text(PRETRAIN)
    experiment = load_experiment("small", tmp_path, overrides={"run.seeds": [1]})
    steps = plan(experiment.run, cpu_kind="unused")
    assert steps[0].settings["seeds"] == "1"
    assert [s.name for s in steps[1:]] == ["collect", "seed1/lam", "seed1/dlam", "seed1/compare"]


@pytest.mark.parametrize("experiment", load_experiments(), ids=lambda e: e.name)
def test_every_committed_experiment_plans_commands_of_existing_modules(experiment) -> None:
    name = experiment.made_by or experiment.name
    steps = plan(load_experiment(name).run, cpu_kind="unused")
    modules = {s.module for s in steps if isinstance(s, Command | Link | Printout)}
    assert modules
    # every step's name is its own (two labellings of one folder would skip the second)
    assert len({s.name for s in steps}) == len(steps)
    assert all(importlib.util.find_spec(m) is not None for m in modules), modules


def test_cli_dry_run_prints_every_step_and_runs_nothing(
    tmp_path: Path, monkeypatch, capsys
) -> None:
    monkeypatch.chdir(tmp_path)
    main(["protocol", "--dry-run"])
    lines = capsys.readouterr().out.splitlines()
    assert (
        lines[0]
        == "[dlam_no_relations_early] require runs/results/synthetic/seed0/dlam_no_relations/done"
    )
    assert lines[3].startswith("[seed0/dlam_no_relations_late] python -m dlam.recipes.pretrain ")
    assert lines[-1].startswith("[seed0/compare] python -m dlam.recipes.compare 'checkpoints=[")
    assert len(lines) == 6
    assert not any(tmp_path.iterdir())


def test_cli_made_by_runs_the_experiment_that_makes_it(capsys) -> None:
    main(["libero_policy_eval", "--dry-run", "--only", "evaluate_policy", "--seeds", "0"])
    lines = capsys.readouterr().out.splitlines()
    assert lines[0] == "[dlam-experiment] libero_policy_eval is made by the run of libero_policy"
    assert [line.split("]")[0] for line in lines[2:]] == [
        "[seed0/action_only/eval",
        "[seed0/lam/eval",
        "[seed0/dlam/eval",
    ]


def test_cli_unknown_experiment_lists_the_experiments(capsys) -> None:
    with pytest.raises(SystemExit) as exit_info:
        main(["nope", "--dry-run"])
    assert exit_info.value.code == 2
    assert "unknown experiment 'nope'; valid experiments: ['bench', 'experts', 'libero'," in (
        capsys.readouterr().err
    )


MULTI_SEED_POLICY = """\
name: pols
kind: policy
title: T
description: D
source: pols
run:
  output: runs/pols
  seeds: [0, 1]
  policies: [action_only, dlam]
  pretrained: runs/small
  policy_data: runs/small/data
  policy_train: ["trainer.steps=7"]
  policy_evaluate: ["suite=mt10"]
"""


def _label(trained_root: str, folder: str, encoder_seed: int) -> Command:
    return Command(
        "label",
        folder,
        "dlam",
        "dlam.recipes.label",
        (
            f"checkpoint=runs/small/seed{encoder_seed}/dlam",
            "data_path=runs/small/data",
            f"labels_path={trained_root}/{folder}/latents",
            "num_threads=1",
            "progress=false",
        ),
        f"{trained_root}/{folder}",
        requires=(f"runs/small/seed{encoder_seed}/dlam",),
        reads=(f"runs/small/seed{encoder_seed}/dlam",),
    )


def _labels_of(steps, seed: int) -> str:
    """The labels_path the training of ``seed``'s dlam policy reads."""
    (train,) = [s for s in steps if s.name == f"seed{seed}/dlam/train"]
    (labels,) = [a for a in train.args if a.startswith("labels_path=")]
    return labels


def test_several_policy_seeds_label_with_each_encoder_seed_into_its_own_folder(
    tmp_path: Path,
) -> None:
    """Without encoder_seed every policy seed reads its own seed's encoder: seed 0's labels keep
    the single-seed layout (labels/<policy>), another seed's go to labels/seed<e>/<policy>, so a
    finished labelling of one encoder is never taken for another's."""
    steps = plan(_experiment(tmp_path, MULTI_SEED_POLICY, "pols").run, cpu_kind="unused")
    labels = [s for s in steps if s.part == "label"]
    assert labels == [
        _label("runs/pols", "labels/dlam", 0),
        _label("runs/pols", "labels/seed1/dlam", 1),
    ]
    assert _labels_of(steps, 0) == "labels_path=runs/pols/labels/dlam/latents"
    assert _labels_of(steps, 1) == "labels_path=runs/pols/labels/seed1/dlam/latents"
    assert len({s.name for s in steps}) == len(steps)


def test_encoder_seed_labels_once_per_variant_for_every_policy_seed(tmp_path: Path) -> None:
    text = MULTI_SEED_POLICY.replace("  seeds: [0, 1]\n", "  seeds: [0, 1, 2]\n  encoder_seed: 1\n")
    steps = plan(_experiment(tmp_path, text, "pols").run, cpu_kind="unused")
    assert [s for s in steps if s.part == "label"] == [_label("runs/pols", "labels/seed1/dlam", 1)]
    # the one labelling comes before the first policy that reads it
    names = [s.name for s in steps]
    assert names.index("labels/seed1/dlam") < names.index("seed0/dlam/train")
    for seed in (0, 1, 2):
        assert _labels_of(steps, seed) == "labels_path=runs/pols/labels/seed1/dlam/latents"
    assert [s.name for s in steps if s.part == "train_policy"] == [
        f"seed{s}/{p}/train" for s in (0, 1, 2) for p in ("action_only", "dlam")
    ]


def test_encoder_seed_must_be_an_int(tmp_path: Path) -> None:
    text = MULTI_SEED_POLICY + "  encoder_seed: zero\n"
    with pytest.raises(ValueError, match=r"pols\.yaml: run\.encoder_seed must be an int"):
        _experiment(tmp_path, text, "pols")


POLICY_LINKS = (
    MULTI_SEED_POLICY
    + """\
  policy_links:
    seed1/action_only: runs/base/seed1/action_only
"""
)


def test_a_linked_policy_is_checked_for_training_and_for_its_evaluation(tmp_path: Path) -> None:
    steps = plan(_experiment(tmp_path, POLICY_LINKS, "pols").run, cpu_kind="unused")
    train, evaluation = [s for s in steps if s.name.startswith("seed1/action_only/")]
    assert train == Link(
        "seed1/action_only/train",
        "action_only",
        "runs/pols/seed1/action_only",
        "runs/base/seed1/action_only",
        (
            "policy=action_only",
            "trainer.steps=7",
            "trainer.seed=1",
            "trainer.num_threads=1",
            "trainer.checkpoint_every=500",
            "trainer.progress=false",
            "output_dir=runs/pols/seed1/action_only",
            "resume=true",
        ),
        "train_policy",
        "dlam.recipes.train_policy",
    )
    # the evaluation lies in the linked folder: the finished run's, its config checked
    assert evaluation == Link(
        "seed1/action_only/eval",
        "action_only",
        "runs/pols/seed1/action_only/eval",
        "runs/base/seed1/action_only/eval",
        (
            "checkpoint=runs/pols/seed1/action_only",
            "suite=mt10",
            "num_workers=2",
            "num_threads=1",
            "progress=false",
            "num_videos=1",
            "output_dir=runs/pols/seed1/action_only/eval",
        ),
        "evaluate_policy",
        "dlam.recipes.evaluate_policy",
        paths=("checkpoint",),
        existing=True,
    )
    assert evaluation.describe().startswith(
        "reuse runs/pols/seed1/action_only/eval = runs/base/seed1/action_only/eval (its config"
    )
    # seed 0 is trained and evaluated as before
    assert [s.part for s in steps if s.name.startswith("seed0/action_only/")] == [
        "train_policy",
        "evaluate_policy",
    ]
    assert isinstance(steps[0], Command)


def test_a_linked_policy_evaluated_elsewhere_is_evaluated_again(tmp_path: Path) -> None:
    text = POLICY_LINKS.replace(
        "  output: runs/pols\n", "  output: runs/pols\n  trained_root: runs/tr\n"
    )
    steps = plan(_experiment(tmp_path, text, "pols").run, cpu_kind="unused")
    train, evaluation = [s for s in steps if s.name.startswith("seed1/action_only/")]
    assert isinstance(train, Link) and isinstance(evaluation, Command)
    assert train.directory == "runs/tr/seed1/action_only"
    assert evaluation.args[0] == "checkpoint=runs/tr/seed1/action_only"
    assert evaluation.directory == "runs/pols/seed1/action_only/eval"


def test_a_policy_link_must_name_a_policy(tmp_path: Path) -> None:
    text = MULTI_SEED_POLICY + "  policy_links: {seed0/lam: runs/elsewhere}\n"
    with pytest.raises(ValueError, match=r"pols\.yaml.*policy_links names \['seed0/lam'\]"):
        _experiment(tmp_path, text, "pols")


def test_cli_dry_run_counts_of_the_transfer_experiments(capsys) -> None:
    main(["metaworld_mt10_encoders", "--dry-run"])
    lines = capsys.readouterr().out.splitlines()
    # run_info, collect, per seed three pretraining runs and the corner2 comparison, the
    # gripperPOV printout of seed 0
    per_seed = [f"seed{s}/{run}" for s in (0, 1, 2) for run in ("lam", "alam", "dlam", "compare")]
    assert [line.split("]")[0][1:] for line in lines] == [
        "run_info",
        "collect",
        *per_seed,
        "compare_gripperPOV",
    ]
    main(["metaworld_mt10_transfer", "--dry-run", "--seeds", "1"])
    lines = capsys.readouterr().out.splitlines()
    # run_info, one labelling per latent variant by the seed-1 encoders, then the 4 policies
    # trained (consecutive: --jobs runs them side by side), then evaluated, then the labels'
    # action probe over every labelling made so far; nothing linked
    names = [line.split("]")[0][1:] for line in lines]
    policies = ("action_only", "lam", "alam", "dlam")
    assert names == [
        "run_info",
        *[f"labels/seed1/{p}" for p in policies[1:]],
        *[f"seed1/{p}/train" for p in policies],
        *[f"seed1/{p}/eval" for p in policies],
        "label_probe",
    ]
    assert "checkpoint=runs/results/metaworld_mt10_encoders/seed1/lam" in lines[1]
    assert not any(" link " in line or "] reuse " in line for line in lines)


def test_cli_dry_run_counts_of_the_libero_transfer_experiments(capsys) -> None:
    main(["libero_object_encoders", "--dry-run", "--seeds", "2"])
    names = [line.split("]")[0][1:] for line in capsys.readouterr().out.splitlines()]
    # the wrist-camera printout (seed 0's checkpoints) is a step whatever the seeds: a seed
    # other than 0 runs with --only collect pretrain compare, as the MT10 encoders
    per_seed = [f"seed2/{r}" for r in ("lam", "alam", "dlam", "compare")]
    assert names == ["run_info", "collect", *per_seed, "compare_robot0_eye_in_hand"]
    main(["libero_object_transfer", "--dry-run", "--seeds", "1"])
    lines = capsys.readouterr().out.splitlines()
    policies = ("action_only", "lam", "alam", "dlam")
    assert [line.split("]")[0][1:] for line in lines] == [
        "run_info",
        "collect",
        *[f"labels/seed1/{p}" for p in policies[1:]],
        *[f"seed1/{p}/train" for p in policies],
        *[f"seed1/{p}/eval" for p in policies],
    ]
    assert "checkpoint=runs/results/libero_object_encoders/seed1/dlam" in lines[4]
    assert "benchmark=libero protocol=openpi" in lines[-1]


def test_policy_label_overrides_reach_every_labelling_and_the_run_info(tmp_path: Path) -> None:
    text = MULTI_SEED_POLICY.replace(
        '  policy_train: ["trainer.steps=7"]\n',
        '  policy_label: ["gap=10"]\n  policy_train: ["trainer.steps=7"]\n'
        '  run_info:\n    label: "{policy_label}"\n',
    )
    steps = plan(_experiment(tmp_path, text, "pols").run, cpu_kind="unused")
    labels = [s for s in steps if s.part == "label"]
    assert [s.args[3] for s in labels] == ["gap=10", "gap=10"]  # after labels_path, per seed
    (info,) = [s for s in steps if isinstance(s, RunInfo)]
    assert info.settings == {"label": "gap=10"}
