"""The policy-benchmark registry and what every benchmark validates before a policy loads."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import pytest
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

from dlam.eval import (
    POLICY_BENCHMARKS,
    LiberoBenchmark,
    MetaWorldBenchmark,
    PolicyBenchmark,
    get_policy_benchmark,
    make_policy_benchmark,
    policy_label,
)
from dlam.recipes import CONFIG_DIR
from dlam.training import LoadedPolicy


def _compose(*overrides: str) -> dict:
    with initialize_config_dir(config_dir=CONFIG_DIR, version_base=None):
        config = compose("evaluate_policy", overrides=["checkpoint=c", *overrides])
    return OmegaConf.to_container(config, resolve=True)


class TestRegistry:
    def test_both_benchmarks_are_registered(self):
        assert POLICY_BENCHMARKS == {"metaworld": MetaWorldBenchmark, "libero": LiberoBenchmark}
        for name, benchmark in POLICY_BENCHMARKS.items():
            assert issubclass(benchmark, PolicyBenchmark) and benchmark.name == name
            assert get_policy_benchmark(name) is benchmark

    @pytest.mark.parametrize("name", sorted(POLICY_BENCHMARKS))
    def test_config_group_builds_its_benchmark(self, name):
        """``benchmark=<name>`` of the recipe config supplies every key the benchmark reads."""
        config = _compose(f"benchmark={name}")
        assert set(POLICY_BENCHMARKS[name].config_keys) <= set(config)
        benchmark = make_policy_benchmark(config)
        assert type(benchmark) is POLICY_BENCHMARKS[name]
        assert benchmark.protocol == config["protocol"]

    def test_metaworld_is_the_default(self):
        config = _compose()
        del config["benchmark"]
        assert type(make_policy_benchmark(config)) is MetaWorldBenchmark

    def test_unknown_name_lists_the_valid_ones(self):
        with pytest.raises(
            ValueError,
            match=r"unknown benchmark 'robocasa'; valid benchmarks: \['libero', 'metaworld'\]",
        ):
            get_policy_benchmark("robocasa")


class TestSettings:
    def test_metaworld_protocol_values_and_overrides(self):
        config = _compose()
        benchmark = make_policy_benchmark(config)
        assert benchmark.episodes == 10 and benchmark.replan_every == 5
        assert benchmark.settings(3) == {
            "env_preset": "alam", "episodes_per_task": 10, "max_episode_steps": 200,
            "replan_every": 3,
        }  # fmt: skip
        config.update(episodes_per_task=2, max_episode_steps=7, replan_every=4)
        overridden = make_policy_benchmark(config)
        assert (overridden.episodes, overridden.max_steps, overridden.replan_every) == (2, 7, 4)

    def test_refusals_before_any_policy_loads(self):
        with pytest.raises(ValueError, match="unknown protocol 'openvla'"):
            make_policy_benchmark({**_compose(), "protocol": "openvla"})
        libero = _compose("benchmark=libero")
        with pytest.raises(ValueError, match="suites=\\['libero_long'\\]"):
            make_policy_benchmark({**libero, "suites": ["libero_long"]})
        with pytest.raises(ValueError, match="may not set \\['resolution'\\]"):
            make_policy_benchmark({**libero, "env_overrides": {"resolution": 8}})


def test_policy_label():
    def loaded(latent_views, encoder):
        config = SimpleNamespace(latent_views=latent_views)
        return LoadedPolicy(None, config, encoder, 3, 1, Path("p"))  # type: ignore[arg-type]

    assert policy_label(loaded((), None)) == "flow policy (action-only)"
    assert policy_label(loaded(("corner2",), {"variant": "dlam"})) == "flow policy + dlam"
