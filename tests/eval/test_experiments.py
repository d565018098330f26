"""The experiment configs (dlam/configs/experiment/): loading, validation, their sections."""

from __future__ import annotations

import shlex
from importlib.resources import files
from pathlib import Path

import pytest

from dlam.eval import EXPERIMENT_KINDS, Experiment, load_experiments
from dlam.recipes.results import render_document

REPO = Path(__file__).resolve().parents[2]
STORE = REPO / "docs" / "results"
EXPERIMENTS = load_experiments()

PRETRAIN = """\
name: {name}
kind: pretrain
title: "A title"
description: >-
  Some prose. Made by `STEPS=10 scripts/results/synthetic.sh`.
comparison: true
"""


def _folder(tmp_path: Path, texts: dict[str, str]) -> Path:
    """A folder of experiment files ``{name: yaml}`` with an ``_order.yaml`` listing them."""
    for name, text in texts.items():
        (tmp_path / f"{name}.yaml").write_text(text)
    order = "".join(f"  - {name}\n" for name in texts)
    (tmp_path / "_order.yaml").write_text(f"order:\n{order}")
    return tmp_path


def _made_by(experiment: Experiment) -> list[str]:
    """The words of the description's "Made by" command."""
    _, _, after = experiment.description.partition("Made by `")
    return shlex.split(after.partition("`")[0])


class TestPackagedExperiments:
    def test_every_file_loads_once_in_order(self) -> None:
        folder = files("dlam.configs") / "experiment"
        names = sorted(
            p.name.removesuffix(".yaml") for p in folder.iterdir() if p.name != "_order.yaml"
        )
        assert sorted(e.name for e in EXPERIMENTS) == names
        assert len({e.name for e in EXPERIMENTS}) == len(EXPERIMENTS)

    def test_kinds_and_order(self) -> None:
        assert {e.kind for e in EXPERIMENTS} == set(EXPERIMENT_KINDS)
        kinds = [e.kind for e in EXPERIMENTS]
        # the pretraining sections first, then the policy evaluations
        assert kinds == sorted(kinds, key=lambda kind: kind == "policy")
        assert EXPERIMENTS[0].name == "synthetic"

    @pytest.mark.parametrize("experiment", EXPERIMENTS, ids=lambda e: e.name)
    def test_made_by_command_matches_the_structured_settings(self, experiment: Experiment) -> None:
        """``script`` and ``environment`` are the description's "Made by" command, word for word."""
        assert experiment.script is not None
        assert (REPO / experiment.script).is_file()
        words = [f"{key}={value}" for key, value in experiment.environment.items()]
        assert _made_by(experiment) == [*words, experiment.script]

    @pytest.mark.parametrize(
        "experiment",
        [e for e in EXPERIMENTS if (STORE / e.name / "run_info.json").is_file()],
        ids=lambda e: e.name,
    )
    def test_each_stored_experiment_renders_its_section(
        self, experiment: Experiment, monkeypatch
    ) -> None:
        monkeypatch.chdir(REPO)
        text = render_document(Path("docs/results"), Path("docs/RESULTS.md"), (experiment,))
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
            description="Some prose. Made by `STEPS=10 scripts/results/synthetic.sh`.",
            comparison=True,
        )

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
        with pytest.raises(ValueError, match=r"a\.yaml.*'bake'.*\['policy', 'pretrain'\]"):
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
        with pytest.raises(ValueError, match=r"_order\.yaml.*\['b'\]"):
            load_experiments(folder)
        (folder / "_order.yaml").write_text("order: [a, b, a]\n")
        with pytest.raises(ValueError, match=r"_order\.yaml.*\['a'\] more than once"):
            load_experiments(folder)

    def test_policy_needs_an_earlier_pretrain_encoder_benchmark(self, tmp_path: Path) -> None:
        policy = (
            "name: p\nkind: policy\ntitle: P\ndescription: Prose.\nsource: p\n"
            "encoder_benchmark: a\n"
        )
        (experiment, _) = load_experiments(
            _folder(tmp_path, {"a": PRETRAIN.format(name="a"), "p": policy})
        )
        assert experiment.name == "a"
        (tmp_path / "_order.yaml").write_text("order: [p, a]\n")
        with pytest.raises(ValueError, match=r"p\.yaml.*encoder_benchmark 'a'"):
            load_experiments(tmp_path)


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
    assert "[dlam-results] synthetic: 0 seed(s) from runs/results/synthetic" in printed
    assert f"[dlam-results] {policy.name}: 0 seed(s) of policies from {policy.source}" in printed
    assert (tmp_path / "docs" / "RESULTS.md").read_text() == (REPO / "docs/RESULTS.md").read_text()
