"""scripts/results/same_config.py: when reuse_run may link a finished run instead of training."""

import subprocess
import sys
from pathlib import Path

import pytest
from omegaconf import OmegaConf

SCRIPT = Path(__file__).parents[2] / "scripts" / "results" / "same_config.py"

DEFAULTS = {"model": {"variant": "dlam", "prior_coef": 0.005, "new_switch": False}, "seed": 0}


def _check(tmp_path: Path, wanted: dict, saved: dict) -> subprocess.CompletedProcess:
    paths = []
    for name, tree in (("wanted", wanted), ("saved", saved), ("defaults", DEFAULTS)):
        path = tmp_path / f"{name}.yaml"
        OmegaConf.save(OmegaConf.create(tree), path)
        paths.append(str(path))
    return subprocess.run(
        [sys.executable, str(SCRIPT), *paths], capture_output=True, text=True, check=False
    )


def _tree(**model) -> dict:
    return {"model": {**DEFAULTS["model"], **model}, "seed": 0, "output_dir": "runs/new"}


def test_identical_configs_match_whatever_the_output_dir(tmp_path):
    saved = {**_tree(), "output_dir": "runs/old"}
    result = _check(tmp_path, _tree(), saved)
    assert result.returncode == 0, result.stderr
    assert result.stderr == ""


def test_a_changed_value_is_refused_and_named(tmp_path):
    result = _check(tmp_path, _tree(prior_coef=0.0), _tree())
    assert result.returncode == 1
    assert "model.prior_coef: wanted 0.0, the saved run has 0.005" in result.stderr


@pytest.mark.parametrize(("wanted_switch", "expected_rc"), [(False, 0), (True, 1)])
def test_a_field_added_after_the_saved_run_must_keep_its_default(
    tmp_path, wanted_switch, expected_rc
):
    saved = _tree()
    del saved["model"]["new_switch"]
    result = _check(tmp_path, _tree(new_switch=wanted_switch), saved)
    assert result.returncode == expected_rc
    if expected_rc:
        assert "model.new_switch: wanted True, the saved run predates it" in result.stderr


def test_a_field_the_new_config_no_longer_has_is_refused(tmp_path):
    saved = _tree(old_field=3)
    result = _check(tmp_path, _tree(), saved)
    assert result.returncode == 1
    assert "model.old_field" in result.stderr
