"""Policy results across seeds: pooling per task, paired differences from action_only, and the
tables RESULTS.md shows with several seeds."""

from __future__ import annotations

import math

from dlam.eval.policy_protocol import (
    TaskResult,
    paired_task_differences,
    pool_task_results,
    summarize_policy_results,
)
from dlam.eval.results_doc import policy_tables

#: The evaluation settings of every fake results.json.
SETTINGS = dict(
    protocol="alam", env_preset="alam", episodes_per_task=4, max_episode_steps=200, replan_every=5
)


def _results(outcomes: dict[str, tuple[int, int]]) -> dict:
    """A results.json of the MetaWorld protocol: task → (successes, episodes)."""
    tasks = [TaskResult(t, [True] * k + [False] * (n - k)) for t, (k, n) in outcomes.items()]
    return {**SETTINGS, **summarize_policy_results(tasks)}


#: seed → policy → task → (successes, episodes).
OUTCOMES = {
    0: {
        "action_only": {"reach": (4, 4), "door-open": (2, 4), "basketball": (0, 4)},
        "dlam": {"reach": (3, 4), "door-open": (3, 4), "basketball": (1, 4)},
    },
    1: {
        "action_only": {"reach": (2, 4), "door-open": (2, 4), "basketball": (1, 4)},
        "dlam": {"reach": (4, 4), "door-open": (0, 4), "basketball": (2, 4)},
    },
}


def _seeds() -> dict[int, dict]:
    return {
        seed: {"results": {p: _results(o) for p, o in policies.items()}, "runs": {}}
        for seed, policies in OUTCOMES.items()
    }


def test_pool_task_results_sums_over_seeds() -> None:
    per_seed = [_seeds()[s]["results"]["action_only"]["tasks"] for s in (0, 1)]
    pooled = pool_task_results(per_seed)
    assert list(pooled) == ["reach", "door-open", "basketball"]
    reach = pooled["reach"]
    assert (reach["successes"], reach["episodes"], reach["seeds"]) == (6, 8, 2)
    assert reach["success_rate"] == 0.75
    # Wilson 95 % of 6/8 by hand: z² = 3.8415; centre (0.75 + z²/16) / (1 + z²/8) = 0.66890,
    # half-width z·sqrt(0.75·0.25/8 + z²/256) / (1 + z²/8) = 0.25963
    low, high = reach["wilson95"]
    assert math.isclose(low, 0.66890 - 0.25963, abs_tol=2e-4)
    assert math.isclose(high, 0.66890 + 0.25963, abs_tol=2e-4)
    assert pooled["basketball"]["successes"] == 1


def test_pool_task_results_keeps_tasks_of_some_seeds() -> None:
    pooled = pool_task_results(
        [{"a": {"successes": 1, "episodes": 2, "errors": ["episode 1: boom"]}}, {}]
    )
    assert pooled["a"]["seeds"] == 1
    assert pooled["a"]["errors"] == 1
    assert pooled["a"]["success_rate"] == 0.5


def test_paired_task_differences() -> None:
    d = paired_task_differences(
        {"a": 0.5, "b": 0.25, "c": 1.0, "x": 1.0}, {"a": 0.25, "b": 0.5, "c": 1.0}
    )
    # common tasks a, b, c: +0.25, −0.25, 0 → mean 0
    assert d == {"tasks": 3, "mean_difference": 0.0, "better": 1, "worse": 1, "tied": 1}
    assert math.isnan(paired_task_differences({"a": 1.0}, {})["mean_difference"])


def test_policy_tables_across_seeds() -> None:
    text = policy_tables(_seeds(), collapsed={"dlam": "informative"})
    # task means: action_only (4 + 2 + 0) / 12 = 50.0 and (2 + 2 + 1) / 12 = 41.7, mean 45.8,
    # sample std 8.33 / √2 = 5.9; dlam 7 / 12 = 58.3 and 6 / 12 = 50.0, mean 54.2, std 5.9
    assert "| policy | seed 0 | seed 1 | mean ± std |" in text
    assert "| action_only | 50.0 | 41.7 | 45.8 ± 5.9 |" in text
    assert "| dlam | 58.3 | 50.0 | 54.2 ± 5.9 |" in text
    assert "Per task (seeds 0, 1, pooled)" in text
    # pooled reach: action_only 6/8 (Wilson [0.409, 0.929] by hand above), dlam 7/8: centre
    # (0.875 + z²/16) / (1 + z²/8) = 0.75335, half-width 0.22424 → [53, 98]
    assert "| reach | 75 [41, 93] (6/8) | 88 [53, 98] (7/8) |" in text
    # door-open 4/8: centre 0.5, half-width z·sqrt(1/32 + z²/256) / (1 + z²/8) = 0.28479
    assert "| door-open | 50 [22, 78] (4/8) | 38 " in text
    # paired, pooled: reach 7/8 − 6/8 = +12.5, door-open 3/8 − 4/8 = −12.5, basketball
    # 3/8 − 1/8 = +25 → mean +8.3 points, better on 2, worse on 1
    assert "| dlam | 3 | +8.3 | 2 | 1 | 0 |" in text
    assert "Cost of the seed 0 runs:" in text


def test_policy_tables_one_seed_show_no_seed_tables() -> None:
    seeds = _seeds()
    text = policy_tables({0: seeds[0]}, collapsed={})
    assert "seed 0 |" not in text
    assert "Paired" not in text
    assert "Cost of" not in text
    assert "Per task (seed 0)" in text
    assert "| reach | 100 [51, 100] (4/4) | 75 [30, 95] (3/4) |" in text
