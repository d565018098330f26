"""dlam.configs.load_yaml: packaged configs as plain Python values, keys dropped, clear errors."""

from __future__ import annotations

import pytest

from dlam.configs import load_yaml


class TestLoadYaml:
    def test_plain_values_in_file_order(self) -> None:
        values = load_yaml("env", "libero_univla")
        assert type(values) is dict and list(values)[:3] == ["_target_", "suite", "task_id"]
        assert type(values["cameras"]) is list and type(values["max_episode_steps"]) is dict
        assert list(values["max_episode_steps"].values()) == [240, 300, 320, 550]

    def test_parsed_as_hydra_parses(self) -> None:
        values = load_yaml("model_size", "cpu")
        assert type(values["mlp_ratio"]) is float and type(values["width"]) is int
        assert values["decoder_latent_norm"] is False

    def test_drop(self) -> None:
        values = load_yaml("env", "metaworld", drop=("_target_", "task"))
        assert "_target_" not in values and "task" not in values and values["seed"] == 0
        with pytest.raises(ValueError, match=r"metaworld.yaml has no \['suite'\]; its keys"):
            load_yaml("env", "metaworld", drop=("_target_", "suite"))

    def test_missing_file_lists_the_group(self) -> None:
        with pytest.raises(
            FileNotFoundError, match=r"no config env/mujoco.yaml; env/ holds .*'metaworld'"
        ):
            load_yaml("env", "mujoco")
        with pytest.raises(FileNotFoundError, match=r"no_group/ holds \[\]"):
            load_yaml("no_group", "cpu")
