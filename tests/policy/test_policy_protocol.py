"""Protocol bookkeeping: Wilson intervals, tier means, macro average before rounding."""

from __future__ import annotations

import math

import pytest

from dlam.eval.policy_protocol import (
    TaskResult,
    get_protocol,
    render_policy_table,
    summarize_policy_results,
    wilson_interval,
)


def test_wilson_against_hand_values():
    # 8 / 10: centre (0.8 + 1.92/10) / 1.384 = 0.7167, half-width 0.2266
    low, high = wilson_interval(8, 10)
    assert low == pytest.approx(0.4902, abs=1e-4) and high == pytest.approx(0.9433, abs=1e-4)
    assert wilson_interval(0, 10)[0] == 0.0 and wilson_interval(10, 10)[1] == pytest.approx(1.0)
    assert wilson_interval(0, 0) == (0.0, 1.0)
    with pytest.raises(ValueError):
        wilson_interval(3, 2)


def test_macro_average_before_rounding():
    tiers = {"easy": ("a", "b", "c"), "medium": ("d",), "hard": ("e",), "very_hard": ("f",)}

    def result(task, wins, n=3):
        return TaskResult(task, [True] * wins + [False] * (n - wins))

    results = [
        result("a", 1),
        result("b", 1),
        result("c", 0),
        result("d", 1),
        result("e", 1),
        result("f", 1),
    ]
    summary = summarize_policy_results(results, tiers=tiers)
    assert summary["tiers"]["easy"]["mean"] == pytest.approx(2 / 9)
    expected = (2 / 9 + 1 / 3 + 1 / 3 + 1 / 3) / 4
    assert summary["average"] == pytest.approx(expected)
    # rounding the tier percentages first (22.2, 33.3, 33.3, 33.3) would give 30.525 -> 30.5
    rounded_first = sum(round(100 * v, 1) for v in (2 / 9, 1 / 3, 1 / 3, 1 / 3)) / 4
    assert round(100 * expected, 2) != round(rounded_first, 2)
    assert summary["task_mean"] == pytest.approx(5 / 18)
    table = render_policy_table(summary, name="x")
    assert "| Method | Easy | Med | Hard | V-Hard | Avg |" in table
    assert f"| x | 22.2 | 33.3 | 33.3 | 33.3 | {100 * expected:.1f} |" in table


def test_missing_tiers_and_crashes():
    summary = summarize_policy_results([TaskResult("reach", [False], ["episode 0: boom"])])
    assert summary["tiers"]["medium"]["mean"] is None
    assert summary["average"] == 0.0
    assert summary["tasks"]["reach"]["errors"] == ["episode 0: boom"]
    assert math.isnan(summarize_policy_results([])["average"])
    assert get_protocol("alam").episodes_per_task == 10
    with pytest.raises(ValueError, match="valid"):
        get_protocol("nope")
