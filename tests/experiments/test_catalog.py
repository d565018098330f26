"""The experiment configs (dlam/configs/experiment/): loading, validation, their sections."""

from __future__ import annotations

from importlib.resources import files
from pathlib import Path

import pytest

from dlam.experiments import EXPERIMENT_KINDS, Experiment, RunSpec, load_document, load_experiments
from dlam.recipes.results import render_document, render_pages

REPO = Path(__file__).resolve().parents[2]
STORE = REPO / "docs" / "results"
EXPERIMENTS = load_experiments()

PRETRAIN = """\
name: {name}
kind: pretrain
title: "A title"
description: >-
  Some prose. Made by `dlam-experiment {name}`.
comparison: true
run:
  output: runs/{name}
  variants: [dlam]
"""


def _folder(tmp_path: Path, texts: dict[str, str]) -> Path:
    """A folder of experiment files ``{name: yaml}`` with a ``_document.yaml`` listing them."""
    for name, text in texts.items():
        (tmp_path / f"{name}.yaml").write_text(text)
    _order(tmp_path, list(texts))
    return tmp_path


def _order(folder: Path, names: list[str]) -> None:
    """Write ``folder/_document.yaml`` with the document order ``names``."""
    order = "".join(f"  - {name}\n" for name in names)
    (folder / "_document.yaml").write_text(f"title: T\nintro: I {{store}}\norder:\n{order}")


def _runner_commands(experiment: Experiment) -> list[str]:
    """The ``dlam-experiment`` commands the description quotes."""
    quoted = experiment.description.split("`")[1::2]
    return [" ".join(q.split()) for q in quoted if q.startswith("dlam-experiment")]


class TestPackagedExperiments:
    def test_every_file_loads_once_in_order(self) -> None:
        folder = files("dlam.configs") / "experiment"
        # _document.yaml (the frame) and _pages.yaml (the results' shared pages) are no
        # experiments
        names = sorted(
            p.name.removesuffix(".yaml") for p in folder.iterdir() if not p.name.startswith("_")
        )
        assert sorted(e.name for e in EXPERIMENTS) == names
        assert len({e.name for e in EXPERIMENTS}) == len(EXPERIMENTS)

    def test_kinds_and_order(self) -> None:
        assert {e.kind for e in EXPERIMENTS} == set(EXPERIMENT_KINDS)
        kinds = [e.kind for e in EXPERIMENTS]
        # the pretraining sections, the policy evaluations, the benchmarks, the printouts
        rank = {"pretrain": 0, "policy": 1, "bench": 2, "printouts": 3}
        assert kinds == sorted(kinds, key=rank.__getitem__)
        assert EXPERIMENTS[0].name == "synthetic"

    @pytest.mark.parametrize("experiment", EXPERIMENTS, ids=lambda e: e.name)
    def test_made_by_command_is_the_runner_on_the_experiment_that_runs_it(
        self, experiment: Experiment
    ) -> None:
        """The description quotes the command that runs this file (or the one its made_by names)."""
        name = experiment.made_by or experiment.name
        assert _runner_commands(experiment) == [f"dlam-experiment {name}"]
        assert "scripts/results" not in experiment.description

    @pytest.mark.parametrize(
        "experiment",
        [e for e in EXPERIMENTS if (STORE / e.name / "run_info.json").is_file()],
        ids=lambda e: e.name,
    )
    def test_each_stored_experiment_renders_its_section(
        self, experiment: Experiment, monkeypatch
    ) -> None:
        monkeypatch.chdir(REPO)
        by_name = {e.name: e for e in EXPERIMENTS}
        # a test split renders beside its validation section, which comes first
        rendered = (
            *([by_name[experiment.validation]] if experiment.validation else []),
            experiment,
        )
        files = render_pages(Path("docs/results"), Path("docs/RESULTS.md"), rendered)
        text = "".join(files.values())
        assert f"## {experiment.title}\n\n{experiment.description}\n" in text

    def test_every_pretrain_store_folder_has_an_experiment(self) -> None:
        if not STORE.is_dir():
            pytest.skip("no docs/results in this checkout")
        stored = {p.parent.name for p in STORE.glob("*/run_info.json")}
        assert stored <= {e.name for e in EXPERIMENTS}


class TestValidation:
    def test_a_good_folder_loads(self, tmp_path: Path) -> None:
        (experiment,) = load_experiments(_folder(tmp_path, {"a": PRETRAIN.format(name="a")}))
        assert experiment == Experiment(
            name="a",
            kind="pretrain",
            title="A title",
            description="Some prose. Made by `dlam-experiment a`.",
            comparison=True,
            run=RunSpec(output="runs/a", runs=experiment.run.runs),
        )
        assert list(experiment.run.runs) == ["dlam"]
        assert experiment.run.runs["dlam"].variant == "dlam"

    def test_unknown_key_is_refused_naming_file_and_key(self, tmp_path: Path) -> None:
        text = PRETRAIN.format(name="a") + "sauce: 1\n"
        with pytest.raises(ValueError, match=r"a\.yaml.*unknown key.*'sauce'"):
            load_experiments(_folder(tmp_path, {"a": text}))

    def test_missing_title_is_refused_naming_file_and_key(self, tmp_path: Path) -> None:
        text = PRETRAIN.format(name="a").replace('title: "A title"\n', "")
        with pytest.raises(ValueError, match=r"a\.yaml.*missing key.*'title'"):
            load_experiments(_folder(tmp_path, {"a": text}))

    def test_a_key_of_the_other_kind_is_refused(self, tmp_path: Path) -> None:
        text = PRETRAIN.format(name="a") + "source: elsewhere\n"
        with pytest.raises(ValueError, match=r"a\.yaml.*'source'"):
            load_experiments(_folder(tmp_path, {"a": text}))

    def test_unknown_kind_lists_the_kinds(self, tmp_path: Path) -> None:
        text = PRETRAIN.format(name="a").replace("kind: pretrain", "kind: bake")
        with pytest.raises(
            ValueError, match=r"a\.yaml.*'bake'.*\['bench', 'policy', 'pretrain', 'printouts'\]"
        ):
            load_experiments(_folder(tmp_path, {"a": text}))

    def test_name_must_be_the_file_name(self, tmp_path: Path) -> None:
        with pytest.raises(ValueError, match=r"b\.yaml.*'a'.*'b'"):
            load_experiments(_folder(tmp_path, {"b": PRETRAIN.format(name="a")}))

    def test_wrong_type_is_refused(self, tmp_path: Path) -> None:
        text = PRETRAIN.format(name="a").replace("comparison: true", "comparison: maybe")
        with pytest.raises(ValueError, match=r"a\.yaml.*comparison must be a bool"):
            load_experiments(_folder(tmp_path, {"a": text}))

    def test_order_must_list_every_file_once(self, tmp_path: Path) -> None:
        folder = _folder(tmp_path, {"a": PRETRAIN.format(name="a")})
        (folder / "b.yaml").write_text(PRETRAIN.format(name="b"))
        with pytest.raises(ValueError, match=r"_document\.yaml.*\['b'\]"):
            load_experiments(folder)
        _order(folder, ["a", "b", "a"])
        with pytest.raises(ValueError, match=r"_document\.yaml.*\['a'\] more than once"):
            load_experiments(folder)

    @pytest.mark.parametrize(
        ("key", "text"),
        [
            (
                "encoder_benchmark",
                "name: p\nkind: policy\ntitle: P\ndescription: Prose.\nsource: p\n"
                "encoder_benchmark: a\nmade_by: a\n",
            ),
            ("validation", PRETRAIN.format(name="p") + "validation: a\n"),
        ],
    )
    def test_a_named_pretrain_experiment_must_come_before(
        self, tmp_path: Path, key: str, text: str
    ) -> None:
        (_, experiment) = load_experiments(
            _folder(tmp_path, {"a": PRETRAIN.format(name="a"), "p": text})
        )
        assert getattr(experiment, key) == "a"
        _order(tmp_path, ["p", "a"])
        with pytest.raises(ValueError, match=rf"p\.yaml.*{key} 'a' is not a pretrain .* before it"):
            load_experiments(tmp_path)

    def test_run_and_made_by_are_exclusive(self, tmp_path: Path) -> None:
        text = PRETRAIN.format(name="a") + "made_by: a\n"
        with pytest.raises(ValueError, match=r"a\.yaml.*either run.*or made_by"):
            load_experiments(_folder(tmp_path, {"a": text}))

    def test_made_by_must_name_an_experiment_with_a_run(self, tmp_path: Path) -> None:
        text = PRETRAIN.format(name="b").split("run:")[0] + "made_by: c\n"
        with pytest.raises(ValueError, match=r"b\.yaml.*made_by 'c'.*\['a'\]"):
            load_experiments(_folder(tmp_path, {"a": PRETRAIN.format(name="a"), "b": text}))

    def test_unknown_run_key_lists_the_valid_ones(self, tmp_path: Path) -> None:
        text = PRETRAIN.format(name="a") + "  steps: 10\n"
        with pytest.raises(ValueError, match=r"a\.yaml.*unknown run key.*'steps'.*'output'"):
            load_experiments(_folder(tmp_path, {"a": text}))

    def test_a_link_must_name_a_trained_run(self, tmp_path: Path) -> None:
        text = PRETRAIN.format(name="a") + "  links: {seed0/alam: runs/elsewhere}\n"
        with pytest.raises(ValueError, match=r"a\.yaml.*links names \['seed0/alam'\]"):
            load_experiments(_folder(tmp_path, {"a": text}))

    def test_vars_interpolate_into_the_run(self, tmp_path: Path) -> None:
        text = PRETRAIN.format(name="a").replace("output: runs/a", "output: ${vars.root}/a")
        (experiment,) = load_experiments(_folder(tmp_path, {"a": text + "vars: {root: /x}\n"}))
        assert experiment.run.output == "/x/a"

    def test_the_document_frame_comes_from_its_file(self, tmp_path: Path) -> None:
        folder = _folder(tmp_path, {"a": PRETRAIN.format(name="a")})
        document = load_document(folder)
        assert (document.title, document.intro, document.order) == ("T", "I {store}", ("a",))
        text = render_document(tmp_path / "store", tmp_path / "doc.md", (), document)
        assert text == f"# T\n\nI {(tmp_path / 'store').as_posix()}\n"


def test_main_gathers_each_experiment_and_renders_the_committed_doc(
    tmp_path: Path, monkeypatch, capsys
) -> None:
    """``main`` walks the experiments: a pretrain one from ``runs/results/<name>``, a policy one
    from its ``source``; with no seeds there, the store is untouched and renders the same doc."""
    import json
    import shutil

    from dlam.recipes.results import main

    if not (REPO / "docs" / "RESULTS.md").is_file():
        pytest.skip("no docs/RESULTS.md in this checkout")
    shutil.copytree(STORE, tmp_path / "docs" / "results")
    policy = next(e for e in EXPERIMENTS if e.kind == "policy" and e.source != e.name)
    for folder in ("synthetic", str(policy.source)):
        (tmp_path / "runs" / "results" / folder).mkdir(parents=True)
        (tmp_path / "runs" / "results" / folder / "run_info.json").write_text(json.dumps({}))
    monkeypatch.chdir(tmp_path)
    main([])
    printed = capsys.readouterr().out
    assert (
        "[dlam-results] synthetic: 0 seed(s) and 0 printout(s) from runs/results/synthetic"
        in printed
    )
    assert (
        f"[dlam-results] {policy.name}: 0 seed(s) of policies and 0 printout(s) from "
        f"{policy.source}"
    ) in printed
    assert (tmp_path / "docs" / "RESULTS.md").read_text() == (REPO / "docs/RESULTS.md").read_text()


class TestTransferComparison:
    """The MT10 comparison is valid only if what differs from the action-only baseline is the
    policy: same data, training and evaluation; encoders pretrained as the candidate protocol."""

    BY_NAME = {e.name: e for e in EXPERIMENTS}

    def test_policies_train_and_evaluate_as_the_action_only_baseline(self) -> None:
        base = self.BY_NAME["metaworld_mt10_policy"].run
        transfer = self.BY_NAME["metaworld_mt10_transfer"].run
        assert transfer.policy_train == base.policy_train
        assert transfer.policy_evaluate == base.policy_evaluate
        assert transfer.workers == base.workers
        # the baseline's collected data, read in place (never collected again)
        data = next(o for o in base.collect if o.startswith("data.path=")).partition("=")[2]
        assert transfer.policy_data == data and transfer.collect is None
        assert transfer.policies == ("action_only", "lam", "alam", "dlam")
        assert transfer.seeds == (0, 1, 2)
        # run folders do not outlive a session: every policy is trained by this experiment
        assert dict(transfer.policy_links) == {}

    def test_encoders_are_the_candidate_protocol_on_both_policy_views(self) -> None:
        from dlam.configs.presets import load_preset

        encoders = self.BY_NAME["metaworld_mt10_encoders"]
        transfer = self.BY_NAME["metaworld_mt10_transfer"]
        assert transfer.encoder_benchmark == encoders.name
        assert transfer.run.pretrained == encoders.run.output
        # each policy seed labelled by the encoders of its own seed, pretrained per session
        assert transfer.run.encoder_seed is None
        assert encoders.run.seeds == transfer.run.seeds
        assert set(encoders.run.variants) == set(transfer.run.policies) - {"action_only"}
        recipes = load_preset("metaworld_wrist").recipes

        def without(overrides, *keys):
            return [o for o in overrides if o.partition("=")[0] not in keys]

        assert without(encoders.run.pretrain, "data.path") == without(
            recipes["pretrain"], "data.path"
        )
        assert not any(o.startswith("sampler.cameras=") for o in encoders.run.pretrain)
        collect = encoders.run.collect
        assert without(collect, "data.path", "data.cameras", "data.env_preset") == without(
            recipes["collect"], "data.path", "data.cameras", "data.env_preset", "data"
        )
        assert "data.env_preset=alam" in collect
        assert "data.cameras=[corner2,gripperPOV]" in collect


class TestLiberoObjectTransfer:
    """The LIBERO-Object comparison is valid only if its encoders see the policies' views as the
    policies see them (same cameras, resolution and render preset) and the policies differ in
    nothing but their targets; its evaluation renders as the demonstrations did."""

    BY_NAME = {e.name: e for e in EXPERIMENTS}

    @staticmethod
    def _settings(overrides) -> dict[str, str]:
        return dict(o.partition("=")[::2] for o in overrides)

    def test_encoders_are_the_candidate_protocol_on_noisy_video_rendered_as_the_demos(
        self,
    ) -> None:
        from dlam.configs.presets import load_preset

        encoders = self.BY_NAME["libero_object_encoders"]
        transfer = self.BY_NAME["libero_object_transfer"]
        assert transfer.encoder_benchmark == encoders.name
        assert transfer.run.pretrained == encoders.run.output
        assert transfer.run.encoder_seed is None and encoders.run.seeds == transfer.run.seeds
        assert set(encoders.run.variants) == set(transfer.run.policies) - {"action_only"}
        recipes = load_preset("metaworld_wrist").recipes
        pretrain = self._settings(encoders.run.pretrain)
        assert {**pretrain, "data": "", "data.path": ""} == {
            **self._settings(recipes["pretrain"]),
            "data": "",
            "data.path": "",
        }
        assert pretrain["data"] == "libero"
        video = self._settings(encoders.run.collect)
        demos = self._settings(transfer.run.collect)
        rendering = ("data", "data.suite", "data.env_preset", "data.render_size", "data.cameras")
        assert {k: video[k] for k in (*rendering, "data.resolution")} == {
            k: demos[k] for k in (*rendering, "data.resolution")
        }
        assert demos["data.env_preset"] == "openpi"
        assert demos["data.cameras"] == "[agentview,robot0_eye_in_hand]"
        # noisy video for the encoders (held, position only), clean demonstrations
        assert video["data.action_noise_std"] == "[0.1,0.1,0.1,0,0,0,0]"
        assert video["data.action_noise_hold_steps"] == "10"
        assert not any(k.startswith("data.action_noise") for k in demos)
        assert video["data.seed"] != demos.get("data.seed", "10")

    def test_policies_train_as_the_mt10_comparison_and_evaluate_with_openpi(self) -> None:
        mt10 = self.BY_NAME["metaworld_mt10_transfer"].run
        run = self.BY_NAME["libero_object_transfer"].run
        assert run.policies == mt10.policies == ("action_only", "lam", "alam", "dlam")
        assert run.seeds == (0, 1, 2) and dict(run.policy_links) == {}
        data = self._settings(run.collect)["data.path"]
        assert run.policy_data == data
        assert self._settings(run.policy_train) == {
            **self._settings(mt10.policy_train),
            "data_path": data,
        }
        evaluate = self._settings(run.policy_evaluate)
        assert evaluate == {
            "benchmark": "libero",
            "protocol": "openpi",
            "suites": "[libero_object]",
            "trials": "reduced",
        }
        assert self._settings(run.collect)["data.init_states"] == "sampled"


class TestHeldOutTestSplit:
    """The test split is valid only if no training or validation episode is in it (tasks and
    seeds) and everything else is what the validation windows measure."""

    BY_NAME = {e.name: e for e in EXPERIMENTS}
    TEST_TASKS = {"bin-picking", "box-close", "hand-insert", "door-lock", "door-unlock"}

    @staticmethod
    def _settings(overrides) -> dict[str, str]:
        return dict(o.partition("=")[::2] for o in overrides)

    def test_tasks_and_seeds_unseen_in_training(self) -> None:
        from dlam.envs import MT50_TASKS

        train = self._settings(self.BY_NAME["metaworld_wrist_mt45"].run.collect)
        test = self._settings(self.BY_NAME["metaworld_wrist_mt45_test"].run.collect)

        def tasks(value: str) -> set[str]:
            return set(value.strip("[]").split(","))

        # MetaWorld's ML45 test tasks: held out by that rule, five of them
        assert tasks(test["data.tasks"]) == self.TEST_TASKS
        assert tasks(train["data.tasks"]) == set(MT50_TASKS) - self.TEST_TASKS
        assert test.get("data.seed") not in (None, train.get("data.seed", "10"))
        # every test episode is read; none was held out for or from anything
        assert test["data.heldout_fraction"] == "0.0"
        differ = {"data.path", "data.tasks", "data.seed", "data.heldout_fraction"}
        assert {k: v for k, v in test.items() if k not in differ | {"data.episodes_per_task"}} == {
            k: v for k, v in train.items() if k not in differ | {"data.episodes_per_task"}
        }

    def test_the_same_six_checkpoints_measured_as_the_validation_windows(self) -> None:
        from dlam.configs.presets import load_preset

        train = self.BY_NAME["metaworld_wrist_mt45"].run
        test = self.BY_NAME["metaworld_wrist_mt45_test"].run
        # the results set the two side by side, after checking the checkpoints are the same
        assert self.BY_NAME["metaworld_wrist_mt45_test"].validation == "metaworld_wrist_mt45"
        assert tuple(train.runs) == (
            "lam",
            "alam",
            "dlam_no_relations",
            "dlam_mean_only",
            "dlam_rho0",
            "dlam",
        )
        assert {n: r.path for n, r in test.runs.items()} == {
            n: f"{train.output}/seed0/{n}" for n in train.runs
        }
        assert train.seeds == (0,)
        assert self._settings(test.compare) == {
            **self._settings(train.compare),
            "data_path": self._settings(test.collect)["data.path"],
            "split": "null",
        }
        # the candidate protocol's pretraining, on the training tasks' data
        recipes = load_preset("metaworld_wrist").recipes
        assert {**self._settings(train.pretrain), "data.path": ""} == {
            **self._settings(recipes["pretrain"]),
            "data.path": "",
        }
