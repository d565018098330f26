"""MetaWorld task / camera catalogue, instructions and protocol presets (no simulator)."""

from __future__ import annotations

import inspect
from pathlib import Path

import hydra
import metaworld.env_dict
import pytest
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

from dlam.envs import (
    METAWORLD_CAMERAS,
    METAWORLD_INSTRUCTIONS,
    METAWORLD_PRESETS,
    METAWORLD_TIERS,
    MT10_TASKS,
    MT50_TASKS,
    canonical_task,
    make_metaworld_env,
    make_metaworld_env_from_preset,
    metaworld_instruction,
    validate_cameras,
)
from dlam.recipes import CONFIG_DIR
from dlam.registry import Registry

ENV_CONFIG_DIR = Path(CONFIG_DIR) / "env"
PRESET_FILES = {
    "default": "metaworld.yaml",
    "alam": "metaworld_alam.yaml",
    "lerobot": "metaworld_lerobot.yaml",
}


class TestTasks:
    def test_mt50_and_mt10_follow_metaworld(self) -> None:
        assert [name + "-v3" for name in MT50_TASKS] == list(metaworld.env_dict.MT50_V3)
        assert [name + "-v3" for name in MT10_TASKS] == list(metaworld.env_dict.MT10_V3)

    def test_tiers_partition_mt50(self) -> None:
        sizes = {tier: len(tasks) for tier, tasks in METAWORLD_TIERS.items()}
        assert sizes == {"easy": 28, "medium": 11, "hard": 6, "very_hard": 5}
        merged = [task for tasks in METAWORLD_TIERS.values() for task in tasks]
        assert sorted(merged) == sorted(MT50_TASKS)

    def test_every_task_has_an_instruction(self) -> None:
        assert set(METAWORLD_INSTRUCTIONS) == set(MT50_TASKS)
        assert all(text.strip() for text in METAWORLD_INSTRUCTIONS.values())
        assert metaworld_instruction("drawer-close-v3") == METAWORLD_INSTRUCTIONS["drawer-close"]

    def test_canonical_task(self) -> None:
        assert canonical_task("reach-v3") == canonical_task("reach") == "reach"

    def test_unknown_task_lists_choices(self) -> None:
        with pytest.raises(ValueError, match="Unknown MetaWorld task 'reach-v2'.*drawer-close"):
            canonical_task("reach-v2")

    def test_cameras(self) -> None:
        assert validate_cameras("corner2") == ("corner2",)
        with pytest.raises(ValueError, match="Unknown MetaWorld camera.*gripperPOV"):
            validate_cameras(["corner2", "wrist"])
        with pytest.raises(ValueError, match="Duplicate"):
            validate_cameras(["corner2", "corner2"])
        with pytest.raises(ValueError, match="At least one camera"):
            validate_cameras([])
        assert "corner2" in METAWORLD_CAMERAS


class TestPresets:
    """The presets are read from their hydra configs: names, builds, hand-checked values."""

    def test_table(self) -> None:
        assert isinstance(METAWORLD_PRESETS, Registry)
        assert METAWORLD_PRESETS.kind == "MetaWorld preset"
        assert list(METAWORLD_PRESETS) == list(PRESET_FILES)

    @pytest.mark.parametrize("preset", list(PRESET_FILES))
    def test_config_builds(self, preset: str) -> None:
        config = OmegaConf.load(ENV_CONFIG_DIR / PRESET_FILES[preset])
        factory = hydra.utils.instantiate(config, _partial_=True)
        assert factory.func is make_metaworld_env
        assert factory.keywords["task"] in MT50_TASKS
        # every preset key is an argument of the factory (a misspelt key fails here)
        inspect.signature(make_metaworld_env).bind("reach", **METAWORLD_PRESETS[preset])

    @pytest.mark.parametrize("preset", list(PRESET_FILES))
    def test_hydra_group_composes_to_preset(self, preset: str) -> None:
        with initialize_config_dir(config_dir=CONFIG_DIR, version_base=None):
            config = compose(overrides=[f"+env={Path(PRESET_FILES[preset]).stem}"])
        values = OmegaConf.to_container(config.env, resolve=True)
        assert values.pop("_target_") == "dlam.envs.make_metaworld_env"
        assert values.pop("task") == "reach"
        assert values == METAWORLD_PRESETS[preset]

    def test_protocol_values(self) -> None:
        default = METAWORLD_PRESETS["default"]
        assert (default["cameras"], default["resolution"]) == (["corner2", "gripperPOV"], 64)
        alam, lerobot = METAWORLD_PRESETS["alam"], METAWORLD_PRESETS["lerobot"]
        assert (alam["max_episode_steps"], alam["seed"], alam["cameras"]) == (200, 10, ["corner2"])
        assert alam["camera_positions"] == {"corner2": [0.75, 0.075, 0.7]}
        assert alam["terminate_on_success"] is False
        assert (lerobot["max_episode_steps"], lerobot["terminate_on_success"]) == (400, True)
        assert lerobot["cameras"] == ["corner2"] and "camera_positions" not in lerobot
        assert all(type(preset["seed"]) is int for preset in METAWORLD_PRESETS.values())

    def test_unknown_preset_lists_choices(self) -> None:
        with pytest.raises(ValueError, match="unknown MetaWorld preset 'libero'.*alam"):
            make_metaworld_env_from_preset("libero", "reach")
