"""dlam.data.collect: the shared CollectOptions and the source registry's contract with the
``configs/data`` groups (no simulator needed)."""

from __future__ import annotations

import dataclasses
import inspect
from pathlib import Path

import pytest
from omegaconf import OmegaConf

from dlam.data import (
    COLLECTION_SOURCES,
    CollectOptions,
    DatasetFormatError,
    collect_expert_rollouts,
)
from dlam.recipes import CONFIG_DIR


def _generated(path: Path) -> bool:
    """A synthetic group (``source: synthetic``, or built on the ``synthetic`` group): its video is
    generated on the fly by pretraining, never collected."""
    config = OmegaConf.load(path)
    return config.get("source") == "synthetic" or "synthetic" in config.get("defaults", [])


#: The data groups a collection writes.
DATA_GROUPS = sorted(
    p.stem for p in (Path(CONFIG_DIR) / "data").glob("*.yaml") if not _generated(p)
)


class TestCollectOptions:
    def test_create(self, tmp_path):
        defaults = {"cameras": ("a", "b"), "fps": 80.0, "max_episode_steps": 200}
        options = CollectOptions.create(str(tmp_path), defaults, {"fps": 20, "seed": 3})
        assert options.path == tmp_path and isinstance(options.path, Path)
        assert options.cameras == ("a", "b") and options.max_episode_steps == 200
        assert options.fps == 20 and isinstance(options.fps, int)  # kept as given
        assert options.seed == 3 and options.episodes_per_task == 10 and options.resume

    def test_unknown_option_lists_valid_ones(self, tmp_path):
        with pytest.raises(TypeError, match=r"\['epsiodes'\].*'episodes_per_task'"):
            CollectOptions.create(tmp_path, {}, {"epsiodes": 2})

    def test_rollout_arguments(self, tmp_path):
        arguments = CollectOptions(tmp_path).rollout_arguments()
        parameters = inspect.signature(collect_expert_rollouts).parameters
        assert set(arguments) <= set(parameters)
        fields = {f.name for f in dataclasses.fields(CollectOptions)}
        assert set(arguments) == fields - {"path", "max_episode_steps"}

    def test_finished(self, tmp_path):
        assert not CollectOptions(tmp_path / "missing").finished()
        (tmp_path / "foreign").mkdir()
        assert not CollectOptions(tmp_path / "foreign", overwrite=True).finished()
        with pytest.raises(DatasetFormatError):
            CollectOptions(tmp_path / "foreign").finished()  # never overwritten silently


@pytest.mark.parametrize("group", DATA_GROUPS)
def test_every_data_group_names_a_source_taking_its_keys(group):
    """``configs/data/<group>.yaml`` names a registered source that accepts each of its keys."""
    config = OmegaConf.to_container(OmegaConf.load(Path(CONFIG_DIR) / "data" / f"{group}.yaml"))
    collect = COLLECTION_SOURCES[config.pop("source")]
    config.pop("path")
    own = set(inspect.signature(collect).parameters)
    shared = {f.name for f in dataclasses.fields(CollectOptions)}
    assert not set(config) - own - shared


def test_registered_sources():
    assert sorted(COLLECTION_SOURCES) == DATA_GROUPS
    with pytest.raises(ValueError, match=r"unknown data.source 'webdataset'; valid sources"):
        COLLECTION_SOURCES["webdataset"]
