"""Policy results across seeds: pooling per task, paired differences from action_only (with their
t-interval over tasks), Wilson intervals, and the tables RESULTS.md shows."""

from __future__ import annotations

import math

import pytest

from dlam.eval.policy_protocol import (
    TaskResult,
    paired_comparison,
    paired_task_differences,
    pool_task_results,
    summarize_policy_results,
    wilson_interval,
)
from dlam.eval.results import policy_tables
from dlam.eval.stats import mean_t95, t975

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
    # common tasks a, b, c: +0.25, −0.25, 0 → mean 0, sample std 0.25, t(0.975; 2) = 4.3027
    half = 4.3027 * 0.25 / math.sqrt(3)
    t95 = d.pop("t95")
    assert t95 == (pytest.approx(-half), pytest.approx(half))
    assert d == {"tasks": 3, "mean_difference": 0.0, "better": 1, "worse": 1, "tied": 1}
    assert math.isnan(paired_task_differences({"a": 1.0}, {})["mean_difference"])


def test_paired_comparison_pools_the_seeds_both_policies_hold() -> None:
    results = {s: seed["results"] for s, seed in _seeds().items()}
    results[2] = {"dlam": _results({"reach": (0, 4), "door-open": (0, 4), "basketball": (0, 4)})}
    c = paired_comparison(results, "dlam")
    # seed 2 lacks action_only and is left out: dlam reach (3 + 4) / 8, door-open 3 / 8,
    # basketball 3 / 8; action_only 6 / 8, 4 / 8, 1 / 8
    assert c["seeds"] == [0, 1]
    assert c["rates"] == {"reach": 0.875, "door-open": 0.375, "basketball": 0.375}
    assert c["baseline_rates"] == {"reach": 0.75, "door-open": 0.5, "basketball": 0.125}
    # differences +1/8, −1/8, +2/8 → mean 1/12
    assert c["mean_difference"] == pytest.approx(1 / 12)
    assert (c["tasks"], c["better"], c["worse"], c["tied"]) == (3, 2, 1, 0)
    none = paired_comparison(results, "dlam", baseline="lam")
    assert (none["seeds"], none["rates"], none["tasks"]) == ([], {}, 0)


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
    # 3/8 − 1/8 = +25 → mean +8.3 points, better on 2, worse on 1; sample std of the three
    # differences √((4.167² + 20.833² + 16.667²) / 2) = 19.094, standard error 19.094 / √3 = 11.024,
    # t(0.975; 2) = 4.3027 → half-width 47.43 → [−39.1, +55.8]
    assert "Per-task success minus action_only's (seeds 0, 1, pooled), percentage points:" in text
    assert "| task | dlam − action_only |" in text
    assert "| reach | +12.5 |\n| door-open | -12.5 |\n| basketball | +25.0 |" in text
    assert "| dlam | 0, 1 | 3 | +8.3 | [-39.1, +55.8] | 2 | 1 | 0 |" in text
    assert "Cost per run over the seeds" in text
    # no run facts: every cost cell is n/a, each policy held by both seeds
    assert "| action_only | 2 | n/a | n/a | n/a | n/a | n/a | n/a |" in text


def _facts(wall_s: float, eval_wall_s: float, threads: int) -> dict:
    return {
        "steps": 6000,
        "batch_size": 32,
        "threads": threads,
        "wall_s": wall_s,
        "eval_wall_s": eval_wall_s,
    }


def test_policy_cost_table_over_seeds() -> None:
    seeds = _seeds()
    seeds[0]["runs"] = {"action_only": _facts(1200, 600, 1), "dlam": _facts(1200, 600, 1)}
    seeds[1]["runs"] = {"action_only": _facts(1800, 900, 1), "dlam": _facts(900, 450, 2)}
    text = policy_tables(seeds, collapsed={})
    assert "| policy | seeds | steps | batch | training threads | training (min) |" in text
    # action_only: training 20 and 30 min → 25.0 ± 7.1 (sample std 10 / √2); samples/s
    # 192000 / 1200 = 160 and / 1800 = 106.7 → 133 ± 38; evaluation 10 and 15 min → 12.5 ± 3.5;
    # 12 episodes each → 1.2 and 0.8 per minute → 1.0 ± 0.3
    assert (
        "| action_only | 2 | 6000 | 32 | 1 | 25.0 ± 7.1 | 133 ± 38 | 12.5 ± 3.5 | 1.0 ± 0.3 |"
        in (text)
    )
    # dlam: one run at each thread count, never averaged together (20 min at 1, 15 at 2); its
    # evaluations (one worker setting) are: 10 and 7.5 min → 8.8 ± 1.8, 1.2 and 1.6 → 1.4 ± 0.3
    assert (
        "| dlam | 2 | 6000 | 32 | 1, 2 | 20.0 at 1; 15.0 at 2 | 160 at 1; 213 at 2 | 8.8 ± 1.8 "
        "| 1.4 ± 0.3 |" in text
    )


def test_policy_tables_one_seed_show_no_seed_tables() -> None:
    seeds = _seeds()
    text = policy_tables({0: seeds[0]}, collapsed={})
    assert "seed 0 |" not in text
    assert "Cost per run" not in text
    assert "Per task (seed 0)" in text
    assert "| reach | 100 [51, 100] (4/4) | 75 [30, 95] (3/4) |" in text
    # the paired comparison of the one seed: reach 3/4 − 4/4 = −25, door-open 3/4 − 2/4 = +25,
    # basketball 1/4 − 0/4 = +25 → mean +8.3; sample std √((33.33² + 16.67² + 16.67²) / 2) =
    # 28.868, standard error 16.667, half-width 4.3027 · 16.667 = 71.71 → [−63.4, +80.0]
    assert "Per-task success minus action_only's (seed 0), percentage points:" in text
    assert "| reach | -25.0 |\n| door-open | +25.0 |\n| basketball | +25.0 |" in text
    assert "| dlam | 0 | 3 | +8.3 | [-63.4, +80.0] | 2 | 1 | 0 |" in text


def test_paired_tables_compare_the_seeds_both_policies_hold() -> None:
    seeds = _seeds()
    # a third seed of action_only alone (0/4 on every task) and a lam of seed 0 alone
    seeds[2] = {"results": {"action_only": _results({t: (0, 4) for t in OUTCOMES[0]["dlam"]})}}
    seeds[2]["runs"] = {}
    seeds[0]["results"]["lam"] = _results(
        {"reach": (4, 4), "door-open": (4, 4), "basketball": (0, 4)}
    )
    text = policy_tables(seeds, collapsed={})
    # dlam against action_only on seeds 0 and 1 only: the same as without seed 2 (above)
    assert "| dlam | 0, 1 | 3 | +8.3 | [-39.1, +55.8] | 2 | 1 | 0 |" in text
    # lam against seed 0's action_only: reach 4/4 − 4/4, door-open 4/4 − 2/4, basketball 0/4 − 0/4
    # → 0, +50, 0: mean +16.7, sample std 28.868, half-width 4.3027 · 16.667 = 71.7
    assert "| lam | 0 | 3 | +16.7 | [-55.0, +88.4] | 1 | 0 | 2 |" in text
    assert (
        "(each policy and action_only pooled over the seeds both hold: dlam seeds 0, 1, pooled; "
        "lam seed 0)" in text
    )
    # the per-task differences likewise: door-open dlam 3/8 − 4/8, lam 4/4 − 2/4
    assert "| door-open | -12.5 | +50.0 |" in text
    # the pooled per-task table says which seeds each policy pools
    assert (
        "Per task (seeds 0, 1, 2, pooled over the seeds holding each policy: action_only 0, 1, 2; "
        "dlam 0, 1; lam 0)" in text
    )


def test_no_paired_tables_without_action_only_and_another_policy() -> None:
    seeds = _seeds()
    alone = {s: {"results": {"dlam": v["results"]["dlam"]}, "runs": {}} for s, v in seeds.items()}
    assert "minus" not in policy_tables(alone, collapsed={})
    only = {
        s: {"results": {"action_only": v["results"]["action_only"]}, "runs": {}}
        for s, v in seeds.items()
    }
    assert "Paired" not in policy_tables(only, collapsed={})


def test_wilson_interval_of_eight_in_ten() -> None:
    # z² = 3.8415: centre (0.8 + z²/20) / (1 + z²/10) = 0.71674, half-width
    # z·sqrt(0.8·0.2/10 + z²/400) / (1 + z²/10) = 0.22658 → [0.490, 0.943]
    low, high = wilson_interval(8, 10)
    assert (round(low, 3), round(high, 3)) == (0.490, 0.943)


def test_t975_table_and_its_expansion() -> None:
    assert t975(1) == 12.7062 and t975(9) == 2.2622 and t975(30) == 2.0423
    # beyond the table, within 1e-5 of the quantile: t(0.975; 40) = 2.021075, t(0.975; 120) =
    # 1.979930; the normal quantile in the limit
    assert math.isclose(t975(40), 2.021075, abs_tol=1e-5)
    assert math.isclose(t975(120), 1.979930, abs_tol=1e-5)
    assert math.isclose(t975(10**6), 1.959964, abs_tol=1e-5)
    assert t975(31) < t975(30)


def test_mean_t95_by_hand() -> None:
    # ten per-task differences, nine 0 and one 20 (alam on docs/results/policy.md): mean 2,
    # squared deviations 9·4 + 18² = 360, sample std √(360 / 9) = 6.3246, standard error
    # 6.3246 / √10 = 2, t(0.975; 9) = 2.2622 → [−2.52, 6.52]
    mean, low, high = mean_t95([0.0] * 8 + [20.0, 0.0])
    assert mean == 2.0
    assert math.isclose(low, 2 - 2.2622 * 2, abs_tol=1e-9)
    assert math.isclose(high, 2 + 2.2622 * 2, abs_tol=1e-9)
    assert math.isnan(mean_t95([1.0])[1]) and mean_t95([1.0])[0] == 1.0
    assert all(math.isnan(v) for v in mean_t95([]))


def test_the_encoders_at_the_label_gap_are_shown_per_view_across_seeds() -> None:
    seeds = _seeds()
    views = {0: ((2.0, 0.5, False), (1.0, 0.0, True)), 1: ((3.0, 1.5, False), (0.0, 0.5, True))}
    for seed, ((a0, a1, ac), (b0, b1, bc)) in views.items():
        seeds[seed]["results"]["dlam"]["encoder"] = {
            "label_gap": 10,
            "informativeness": {
                "corner2": {"gap_zero_db": a0, "gap_shuffled_db": a1, "collapsed": ac},
                "gripperPOV": {"gap_zero_db": b0, "gap_shuffled_db": b1, "collapsed": bc},
            },
        }
    text = policy_tables(seeds, collapsed={})
    assert (
        "| policy | label gap | corner2: true z − z=0 | corner2: true z − other z | corner2: "
        "collapsed | gripperPOV: true z − z=0 | gripperPOV: true z − other z | gripperPOV: "
        "collapsed |"
    ) in text
    # corner2: gaps 2 and 3 (mean 2.5, sample std 0.71), 0.5 and 1.5 (1.0 ± 0.71), collapsed in
    # neither seed; gripperPOV: 1 and 0 (0.5 ± 0.71), 0 and 0.5 (0.25 ± 0.35), collapsed in both
    assert (
        "| dlam | 10 | +2.50 ± 0.71 | +1.00 ± 0.71 | 0/2 | +0.50 ± 0.71 | +0.25 ± 0.35 | 2/2 |"
    ) in text
    assert "label gap" not in policy_tables(_seeds(), collapsed={})  # no record: no table
