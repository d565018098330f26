"""LIBERO policy-evaluation protocols: presets, trial counts, suite means and the Table 2 layout.

A protocol pairs an env preset of :data:`dlam.envs.LIBERO_PRESETS` (step limit per suite, the
dummy-action wait, render sizes, seed) with the evaluation-side settings: trials per task (one
per fixed init state, in order) and re-planning. ``trials`` picks how many of those trials run:
``"full"`` (the protocol's count: 50 for openpi / UniVLA, 10 for LeRobot), ``"reduced"``
(:data:`REDUCED_TRIALS` per task, a few hours on a 2-core CPU) or an explicit count. Trial ``i``
of every task starts from init state ``i``, so a reduced run is the first trials of the full one.

The headline number (the paper's Table 2: Spatial / Object / Goal / Long and their average) is
the mean of the suite means, each the mean of its tasks' success rates, computed on unrounded
values; rounding happens only when rendering.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from dlam.eval.policy_protocol import TaskResult, render_success_table, summarize_policy_results
from dlam.registry import Registry

__all__ = [
    "LIBERO_POLICY_PROTOCOLS",
    "LIBERO_TABLE_SUITES",
    "REDUCED_TRIALS",
    "SUITE_LABELS",
    "TRIAL_PRESETS",
    "LiberoPolicyProtocol",
    "get_libero_protocol",
    "libero_task_key",
    "render_libero_table",
    "resolve_trials",
    "summarize_libero_results",
]

#: The four suites of the paper's Table 2, in its column order.
LIBERO_TABLE_SUITES: tuple[str, ...] = (
    "libero_spatial",
    "libero_object",
    "libero_goal",
    "libero_10",
)
#: Column headers of the paper's Table 2, per suite.
SUITE_LABELS: dict[str, str] = {
    "libero_spatial": "Spatial",
    "libero_object": "Object",
    "libero_goal": "Goal",
    "libero_10": "Long",
    "libero_90": "LIBERO-90",
}
#: Trials per task of ``trials="reduced"``: 3 x 40 tasks = 120 episodes for the four suites,
#: about 2-3 hours on 2 cores with one worker (LIBERO steps cost 0.1-0.2 s with both cameras).
REDUCED_TRIALS = 3
#: Named trial counts (``None``: the protocol's own count).
TRIAL_PRESETS: dict[str, int | None] = {"reduced": REDUCED_TRIALS, "full": None}


@dataclass(frozen=True)
class LiberoPolicyProtocol:
    """Evaluation-side settings of a LIBERO protocol.

    Attributes:
        env_preset: the :data:`~dlam.envs.LIBERO_PRESETS` entry (step limits per suite, wait,
            render and output sizes, render settings, seed).
        trials_per_task: trials of ``trials="full"``; trial ``i`` starts from init state ``i``.
        replan_every: executed actions between re-plans (``None``: the policy's own setting).
    """

    env_preset: str
    trials_per_task: int
    replan_every: int | None = None


#: Named protocols (PROTOCOLS.md, LIBERO): openpi / OpenVLA (50 trials, replan every 5),
#: UniVLA (its longer step limits), LeRobot (10 episodes per task).
LIBERO_POLICY_PROTOCOLS: Registry[LiberoPolicyProtocol] = Registry(
    "LIBERO protocol",
    {
        "openpi": LiberoPolicyProtocol(env_preset="openpi", trials_per_task=50, replan_every=5),
        "univla": LiberoPolicyProtocol(env_preset="univla", trials_per_task=50),
        "lerobot": LiberoPolicyProtocol(env_preset="lerobot", trials_per_task=10),
    },
)


def get_libero_protocol(name: str) -> LiberoPolicyProtocol:
    """The protocol ``name``; an unknown name raises ``ValueError`` listing the valid ones."""
    return LIBERO_POLICY_PROTOCOLS[name]


def resolve_trials(trials: str | int, protocol: LiberoPolicyProtocol) -> int:
    """Trials per task: ``"full"`` (the protocol's), ``"reduced"`` (at most
    :data:`REDUCED_TRIALS`) or a positive count up to the protocol's.

    Raises:
        ValueError: on an unknown name or a count outside ``[1, protocol.trials_per_task]``
            (there are no more fixed init states than that).
    """
    limit = protocol.trials_per_task
    if isinstance(trials, str):
        if trials not in TRIAL_PRESETS:
            raise ValueError(
                f"trials={trials!r}; expected one of {sorted(TRIAL_PRESETS)} or a count"
            )
        count = TRIAL_PRESETS[trials]
        return limit if count is None else min(count, limit)
    if isinstance(trials, bool) or not isinstance(trials, int) or not 1 <= trials <= limit:
        raise ValueError(
            f"trials={trials!r}; a count must be an int in [1, {limit}] (the protocol's trials)"
        )
    return trials


def libero_task_key(suite: str, task_id: int) -> str:
    """The results key of a task: ``"<suite>/<task_id>"`` (e.g. ``"libero_goal/3"``)."""
    return f"{suite}/{task_id}"


def summarize_libero_results(
    results: Mapping[str, Sequence[TaskResult]],
    *,
    instructions: Mapping[str, str] | None = None,
) -> dict[str, Any]:
    """Per-task rates with Wilson intervals, suite means and their average.

    Args:
        results: suite → its tasks' :class:`~dlam.eval.policy_protocol.TaskResult` (task
            names as :func:`libero_task_key` makes them).

    Keyword Args:
        instructions: task key → its instruction, stored with the task's entry.

    Returns:
        ``{"tasks": {key: {..., "suite", "instruction"}}, "suites": {suite: {"mean",
        "tasks"}}, "average": float, "task_mean": float}`` (as
        :func:`~dlam.eval.policy_protocol.summarize_policy_results`, suites in place of tiers):
        ``suites`` lists the four Table 2 suites first (``mean`` ``None`` when not evaluated),
        then any other evaluated suite; ``average`` is the unrounded mean of the non-empty
        suite means.
    """
    flat = [result for suite_results in results.values() for result in suite_results]
    order = [*LIBERO_TABLE_SUITES, *(s for s in results if s not in LIBERO_TABLE_SUITES)]
    suites = {suite: [r.task for r in results.get(suite, ())] for suite in order}
    summary = summarize_policy_results(flat, tiers=suites)
    summary["suites"] = summary.pop("tiers")
    for suite, keys in suites.items():
        for key in keys:
            summary["tasks"][key]["suite"] = suite
            summary["tasks"][key]["instruction"] = (instructions or {}).get(key)
    return {key: summary[key] for key in ("tasks", "suites", "average", "task_mean")}


def render_libero_table(summary: Mapping[str, Any], *, name: str = "policy") -> str:
    """Markdown in the layout of the paper's Table 2 (Spatial / Object / Goal / Long and Avg,
    percent with one decimal), then one row per task with its Wilson 95 % interval."""
    suites = summary["suites"]

    def task_label(key: str, result: Mapping[str, Any]) -> str:
        instruction = result.get("instruction")
        return f"{key}: {instruction}" if instruction else key

    return render_success_table(
        {suite: suites[suite]["mean"] for suite in suites},
        summary["average"],
        summary["tasks"],
        name=name,
        labels=SUITE_LABELS,
        task_label=task_label,
        trials_header="Trials",
    )
