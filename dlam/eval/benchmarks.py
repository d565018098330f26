"""The policy benchmarks by name: what ``python -m dlam.recipes.evaluate_policy benchmark=<name>``
(the config group ``configs/benchmark``) evaluates on."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from dlam.eval.libero_benchmark import LiberoBenchmark
from dlam.eval.metaworld_benchmark import MetaWorldBenchmark
from dlam.eval.policy_benchmark import PolicyBenchmark
from dlam.registry import Registry

__all__ = ["POLICY_BENCHMARKS", "get_policy_benchmark", "make_policy_benchmark"]

#: Benchmark name -> its :class:`~dlam.eval.policy_benchmark.PolicyBenchmark` class.
POLICY_BENCHMARKS: Registry[type[PolicyBenchmark]] = Registry(
    "benchmark", {benchmark.name: benchmark for benchmark in (MetaWorldBenchmark, LiberoBenchmark)}
)


def get_policy_benchmark(name: str) -> type[PolicyBenchmark]:
    """The benchmark class registered as ``name``.

    Raises:
        UnknownNameError: an unknown name (a ``ValueError``; the message lists the valid ones).
    """
    return POLICY_BENCHMARKS[name]


def make_policy_benchmark(config: Mapping[str, Any]) -> PolicyBenchmark:
    """The benchmark of a composed ``evaluate_policy`` config: ``config["benchmark"]``
    (default ``"metaworld"``) built from its keys
    (:meth:`~dlam.eval.policy_benchmark.PolicyBenchmark.from_config`)."""
    return get_policy_benchmark(config.get("benchmark", "metaworld")).from_config(config)
