"""Named presets: expansion order, errors, the recorded block, and equality with the experiment
records that ran the same settings."""

from __future__ import annotations

import sys

import pytest
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

from dlam.configs.presets import (
    PresetError,
    expand_preset,
    load_preset,
    preset_names,
    with_preset,
)
from dlam.experiments import load_experiment
from dlam.experiments.reuse import flatten
from dlam.recipes import CONFIG_DIR

#: Recipe name -> primary config it composes, and the extra overrides compose needs.
RECIPES = {
    "collect": ("collect", []),
    "pretrain": ("pretrain", []),
    "evaluate": ("evaluate", ["checkpoint=x"]),
    "compare": ("compare", ["checkpoints=[x]"]),
}
#: Keys that are where a run reads or writes, or the preset's own record.
LOCATION_KEYS = ("output_dir", "data.path", "data_path", "preset.name", "preset.departures")


def _compose(recipe: str, overrides: list[str]) -> dict:
    name, extra = RECIPES[recipe]
    with initialize_config_dir(config_dir=CONFIG_DIR, version_base=None):
        cfg = compose(name, overrides=[*extra, *overrides])
    return OmegaConf.to_container(cfg, resolve=True)


def test_expansion_stands_where_the_preset_stands():
    preset = load_preset("synthetic_pan")
    expanded = expand_preset(["model=alam", "preset=synthetic_pan", "trainer.steps=5"], "pretrain")
    listed = list(preset.recipes["pretrain"])
    assert expanded[0] == "model=alam"
    assert expanded[1 : 1 + len(listed)] == listed
    assert expanded[1 + len(listed)] == "preset.name=synthetic_pan"
    assert expanded[-1] == "trainer.steps=5"
    assert expand_preset(["a=1", "--cfg", "job"], "pretrain") == ["a=1", "--cfg", "job"]


def test_an_override_after_the_preset_wins_one_before_it_loses():
    cfg = _compose(
        "pretrain",
        expand_preset(["trainer.steps=7", "preset=synthetic_pan", "optim.lr=0.5"], "pretrain"),
    )
    assert cfg["trainer"]["steps"] == 600  # the preset's, set after trainer.steps=7
    assert cfg["optim"]["lr"] == 0.5
    assert cfg["data"]["source"] == "synthetic" and cfg["data"]["video"] == "translation"
    assert cfg["model_size"]["fusion"] == "early"
    assert cfg["preset"] == {"name": "synthetic_pan", "departures": ["model_size.fusion=early"]}


def test_without_a_preset_the_record_is_empty():
    assert _compose("pretrain", [])["preset"] == {"name": None, "departures": []}


@pytest.mark.parametrize(
    ("overrides", "recipe", "message"),
    [
        (["preset=nope"], "pretrain", "the presets are"),
        (["preset=synthetic_pan"], "collect", "no settings for the collect recipe"),
        (["preset=paper", "preset=synthetic_pan"], "pretrain", "one preset per run"),
    ],
)
def test_refusals(overrides, recipe, message):
    with pytest.raises(PresetError, match=message):
        expand_preset(overrides, recipe)


@pytest.mark.parametrize("name", preset_names())
def test_every_preset_composes_for_its_recipes(name):
    preset = load_preset(name)
    assert preset.title and preset.description
    recipes = set(preset.recipes) | ({"compare"} if "evaluate" in preset.recipes else set())
    for recipe in recipes:
        cfg = _compose(recipe, preset.overrides(recipe))
        assert cfg["preset"] == {"name": name, "departures": list(preset.departures)}


def _experiment_lists(name: str, data_path: str | None) -> dict[str, list[str]]:
    overrides = {"vars.data": data_path} if data_path else None
    run = load_experiment(name, overrides=overrides).run
    lists = {"pretrain": list(run.pretrain), "compare": list(run.compare or ())}
    if run.collect is not None:
        lists["collect"] = ["data=metaworld", *run.collect]
    return lists


@pytest.mark.parametrize("name", [n for n in preset_names() if load_preset(n).experiment])
def test_a_preset_is_the_protocol_of_its_experiment(name):
    """Composed from the preset or from the experiment record that ran it, every recipe's config
    is the same, where the run reads and writes aside (and `precision`, which every experiment
    pins to `auto`, the default)."""
    preset = load_preset(name)
    pretrain = preset.recipes.get("pretrain", ())
    data_path = next((o.split("=", 1)[1] for o in pretrain if o.startswith("data.path=")), None)
    for recipe, overrides in _experiment_lists(preset.experiment, data_path).items():
        mine = flatten(_compose(recipe, preset.overrides(recipe)))
        theirs = flatten(_compose(recipe, overrides))
        assert theirs.get("precision", "auto") == "auto"
        different = {
            k: (mine.get(k), theirs.get(k))
            for k in set(mine) | set(theirs)
            if mine.get(k) != theirs.get(k) and k not in LOCATION_KEYS
        }
        assert not different, (recipe, different)


def test_the_decorator_expands_the_command_line(monkeypatch):
    seen = []

    @with_preset("evaluate")
    def entry():
        seen.append(list(sys.argv[1:]))

    monkeypatch.setattr(sys, "argv", ["dlam-evaluate", "preset=synthetic_pan", "gap=2"])
    entry()
    assert seen[0][0] == "synthetic=true" and seen[0][-1] == "gap=2"
    assert "preset.name=synthetic_pan" in seen[0]
