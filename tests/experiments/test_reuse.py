"""dlam.experiments.reuse: when a finished run may stand in for a new one, and the link."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from experiment_fakes import calls, fake_python

from dlam.experiments import ReuseRefused, differences, link_run

DEFAULTS = {"model": {"variant": "dlam", "prior_coef": 0.005, "new_switch": False}, "seed": 0}


def _tree(**model) -> dict:
    return {"model": {**DEFAULTS["model"], **model}, "seed": 0, "output_dir": "runs/new"}


class TestDifferences:
    def test_identical_configs_match_whatever_the_output_dir(self) -> None:
        assert differences(_tree(), {**_tree(), "output_dir": "runs/old"}, DEFAULTS) == []

    def test_the_thread_count_is_not_how_a_run_was_trained(self) -> None:
        two, one = _tree(), _tree()
        two["trainer"], one["trainer"] = (
            {"num_threads": 2, "steps": 5},
            {"num_threads": 1, "steps": 5},
        )
        assert differences(two, one, DEFAULTS) == []
        one["trainer"]["steps"] = 6  # the other trainer keys still count
        assert differences(two, one, DEFAULTS) == ["trainer.steps: wanted 5, the saved run has 6"]

    def test_a_changed_value_is_refused_and_named(self) -> None:
        assert differences(_tree(prior_coef=0.0), _tree(), DEFAULTS) == [
            "model.prior_coef: wanted 0.0, the saved run has 0.005"
        ]

    @pytest.mark.parametrize(("wanted_switch", "matches"), [(False, True), (True, False)])
    def test_a_field_added_after_the_saved_run_must_keep_its_default(
        self, wanted_switch: bool, matches: bool
    ) -> None:
        saved = _tree()
        del saved["model"]["new_switch"]
        lines = differences(_tree(new_switch=wanted_switch), saved, DEFAULTS)
        expected = (
            []
            if matches
            else ["model.new_switch: wanted True, the saved run predates it (default False)"]
        )
        assert lines == expected

    def test_a_field_the_new_config_no_longer_has_is_refused(self) -> None:
        assert differences(_tree(), _tree(old_field=3), DEFAULTS) == [
            "model.old_field: wanted '<absent>', the saved run has 3"
        ]


OVERRIDES = ("model=dlam", "trainer.steps=20", "output_dir=runs/new")


def _finished_run(folder: Path, saved: dict) -> Path:
    """A finished run whose ``.hydra/config.yaml`` is ``saved`` (JSON is YAML)."""
    (folder / ".hydra").mkdir(parents=True)
    (folder / ".hydra" / "config.yaml").write_text(json.dumps(saved))
    (folder / "done").touch()
    return folder


class TestLinkRun:
    """The fake interpreter resolves ``--cfg job`` as ``{"groups": {...}, dotted keys nested}``."""

    def test_equal_config_is_linked(self, tmp_path: Path, monkeypatch) -> None:
        python, log = fake_python(tmp_path)
        monkeypatch.setenv("FAKE_LOG", str(log))
        saved = {"groups": {"model": "dlam"}, "trainer": {"steps": "20"}, "output_dir": "x"}
        source = _finished_run(tmp_path / "old", saved)
        target = tmp_path / "exp" / "seed0" / "dlam"
        assert link_run(target, source, OVERRIDES, python=python)
        assert target.is_symlink() and target.resolve() == source.resolve()
        # the wanted config, then the overrides of undotted keys only (the group choices; the
        # defaults of fields the saved run predates)
        argvs = [c["argv"] for c in calls(log)]
        assert argvs == [
            ["-m", "dlam.recipes.pretrain", *OVERRIDES, "--cfg", "job"],
            ["-m", "dlam.recipes.pretrain", "model=dlam", "output_dir=runs/new", "--cfg", "job"],
        ]
        # an existing folder is left alone, without asking the recipe again
        assert not link_run(target, source, OVERRIDES, python=python)
        assert len(calls(log)) == 2

    def test_different_config_is_refused_naming_the_key(self, tmp_path: Path, monkeypatch) -> None:
        python, log = fake_python(tmp_path)
        monkeypatch.setenv("FAKE_LOG", str(log))
        saved = {"groups": {"model": "dlam"}, "trainer": {"steps": "40"}}
        source = _finished_run(tmp_path / "old", saved)
        target = tmp_path / "exp" / "dlam"
        with pytest.raises(
            ReuseRefused, match="trainer.steps: wanted '20', the saved run has '40'"
        ):
            link_run(target, source, OVERRIDES, python=python)
        assert not target.exists() and not target.is_symlink()

    def test_unfinished_source_is_refused(self, tmp_path: Path, monkeypatch) -> None:
        python, log = fake_python(tmp_path)
        monkeypatch.setenv("FAKE_LOG", str(log))
        source = _finished_run(tmp_path / "old", {"groups": {"model": "dlam"}})
        (source / "done").unlink()
        with pytest.raises(ReuseRefused, match="is not a finished run"):
            link_run(tmp_path / "new", source, OVERRIDES, python=python)
        assert calls(log) == []


class TestPolicyReuse:
    """A finished policy run: its training config, then its evaluation inside the linked folder."""

    def test_a_policy_is_linked_and_its_evaluation_checked_through_the_link(
        self, tmp_path: Path, monkeypatch
    ) -> None:
        python, log = fake_python(tmp_path)
        monkeypatch.setenv("FAKE_LOG", str(log))
        source = _finished_run(
            tmp_path / "old" / "seed0" / "action_only",
            {"groups": {"policy": "action_only"}, "trainer": {"steps": "6"}},
        )
        target = tmp_path / "new" / "seed0" / "action_only"
        train = ("policy=action_only", "trainer.steps=6", f"output_dir={target}")
        assert link_run(target, source, train, python=python, module="dlam.recipes.train_policy")
        # the evaluation's checkpoint names the new folder, the saved one the old: the same
        # folder through the link (the fake recipe files an undotted key under groups)
        _finished_run(source / "eval", {"groups": {"checkpoint": str(source)}, "a": {"b": "1"}})
        evaluation = (f"checkpoint={target}", "a.b=1", f"output_dir={target / 'eval'}")
        module = "dlam.recipes.evaluate_policy"
        keys = {"module": module, "paths": ("groups.checkpoint",), "existing": True}
        assert not link_run(target / "eval", source / "eval", evaluation, python=python, **keys)
        modules = [c["argv"][1] for c in calls(log)]
        assert modules == ["dlam.recipes.train_policy"] * 2 + [module] * 2
        # another evaluation setting is refused, and so is a folder that is not the source's
        with pytest.raises(ReuseRefused, match="a.b: wanted '2', the saved run has '1'"):
            link_run(
                target / "eval", source / "eval", (*evaluation[:1], "a.b=2"), python=python, **keys
            )
        with pytest.raises(ReuseRefused, match="is not .* through a link"):
            link_run(tmp_path / "elsewhere", source / "eval", evaluation, python=python, **keys)

    def test_without_paths_a_checkpoint_through_a_link_differs(self) -> None:
        saved = {"checkpoint": "runs/old/seed0/action_only"}
        assert differences({"checkpoint": "runs/new/seed0/action_only"}, saved, {}) == [
            "checkpoint: wanted 'runs/new/seed0/action_only', the saved run has "
            "'runs/old/seed0/action_only'"
        ]
