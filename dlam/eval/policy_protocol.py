"""Policy success protocols: presets, per-task Wilson intervals, tier means and their macro average.

The MetaWorld headline number is the macro average of the four tier means (Easy, Medium, Hard,
Very Hard; PROTOCOLS.md), computed on unrounded values; rounding happens only when rendering.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from dlam.envs.metaworld_tasks import METAWORLD_TIERS, MT10_TASKS, MT50_TASKS
from dlam.eval.stats import mean_t95
from dlam.registry import Registry

__all__ = [
    "POLICY_PROTOCOLS",
    "SUITES",
    "TIER_LABELS",
    "PolicyProtocol",
    "TaskResult",
    "get_protocol",
    "paired_comparison",
    "paired_task_differences",
    "pool_common_seeds",
    "pool_task_results",
    "render_policy_table",
    "render_success_table",
    "summarize_policy_results",
    "wilson_interval",
]

#: Task suites of the evaluation recipe.
SUITES: dict[str, tuple[str, ...]] = {"mt50": MT50_TASKS, "mt10": MT10_TASKS}
#: Column headers of the paper's Table 1, per tier.
TIER_LABELS: dict[str, str] = {
    "easy": "Easy",
    "medium": "Med",
    "hard": "Hard",
    "very_hard": "V-Hard",
}


@dataclass(frozen=True)
class PolicyProtocol:
    """Evaluation-side settings of a protocol (the env side is a
    :data:`~dlam.envs.METAWORLD_PRESETS` entry of the same name).

    Attributes:
        env_preset: the env preset.
        episodes_per_task: episodes per task.
        replan_every: executed actions between re-plans (``None``: the policy's own setting).
        seed_stride: episode ``e`` of a task runs with env seed ``preset seed + seed_stride * e``.
    """

    env_preset: str
    episodes_per_task: int
    replan_every: int | None = None
    seed_stride: int = 1


#: Named protocols (PROTOCOLS.md).
POLICY_PROTOCOLS: Registry[PolicyProtocol] = Registry(
    "protocol",
    {
        "alam": PolicyProtocol(env_preset="alam", episodes_per_task=10, replan_every=5),
        "lerobot": PolicyProtocol(env_preset="lerobot", episodes_per_task=10),
        "default": PolicyProtocol(env_preset="default", episodes_per_task=10),
    },
)


def get_protocol(name: str) -> PolicyProtocol:
    """The protocol ``name``; an unknown name raises ``ValueError`` listing the valid ones."""
    return POLICY_PROTOCOLS[name]


def wilson_interval(
    successes: int, trials: int, *, z: float = 1.959963984540054
) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion (95 % for the default ``z``).

    Returns:
        ``(low, high)`` in [0, 1]; ``(0, 1)`` when ``trials`` is 0.
    """
    if not 0 <= successes <= trials:
        raise ValueError(f"need 0 <= successes <= trials, got {successes} / {trials}")
    if trials == 0:
        return 0.0, 1.0
    p = successes / trials
    denom = 1.0 + z * z / trials
    centre = (p + z * z / (2 * trials)) / denom
    half = z * math.sqrt(p * (1 - p) / trials + z * z / (4 * trials * trials)) / denom
    return max(0.0, centre - half), min(1.0, centre + half)


@dataclass
class TaskResult:
    """Outcomes of one task's episodes.

    Attributes:
        task: the task name.
        successes: per episode, whether it succeeded (a crashed episode counts as a failure).
        errors: per crashed episode, ``"episode <e>: <reason>"``.
    """

    task: str
    successes: list[bool] = field(default_factory=list)
    errors: list[str] = field(default_factory=list)

    @property
    def rate(self) -> float:
        return sum(self.successes) / len(self.successes) if self.successes else math.nan

    def to_json(self) -> dict[str, Any]:
        low, high = wilson_interval(sum(self.successes), len(self.successes))
        return {
            "episodes": len(self.successes),
            "successes": int(sum(self.successes)),
            "success_rate": self.rate,
            "wilson95": [low, high],
            "per_episode": [bool(s) for s in self.successes],
            "errors": list(self.errors),
        }


def summarize_policy_results(
    results: Sequence[TaskResult], *, tiers: Mapping[str, Sequence[str]] = METAWORLD_TIERS
) -> dict[str, Any]:
    """Per-task rates with Wilson intervals, tier means and the macro average.

    Args:
        results: one :class:`TaskResult` per evaluated task.

    Keyword Args:
        tiers: tier name → its tasks.

    Returns:
        ``{"tasks": {task: TaskResult.to_json()}, "tiers": {tier: {"mean", "tasks"}},
        "average": float, "task_mean": float}``. A tier's mean averages its evaluated tasks' rates
        (``None`` for a tier with none); ``average`` is the unrounded mean of the non-empty tier
        means; ``task_mean`` the plain mean over tasks.
    """
    by_task = {r.task: r for r in results}
    tier_out: dict[str, dict[str, Any]] = {}
    for tier, tasks in tiers.items():
        rates = [by_task[t].rate for t in tasks if t in by_task]
        tier_out[tier] = {
            "mean": sum(rates) / len(rates) if rates else None,
            "tasks": [t for t in tasks if t in by_task],
        }
    means = [v["mean"] for v in tier_out.values() if v["mean"] is not None]
    rates = [r.rate for r in results]
    return {
        "tasks": {r.task: r.to_json() for r in results},
        "tiers": tier_out,
        "average": sum(means) / len(means) if means else math.nan,
        "task_mean": sum(rates) / len(rates) if rates else math.nan,
    }


def _pct(value: float | None) -> str:
    return "–" if value is None or math.isnan(value) else f"{100 * value:.1f}"


def render_success_table(
    groups: Mapping[str, float | None],
    average: float,
    tasks: Mapping[str, Mapping[str, Any]],
    *,
    name: str = "policy",
    labels: Mapping[str, str] | None = None,
    task_label: Callable[[str, Mapping[str, Any]], str] | None = None,
    trials_header: str = "Episodes",
) -> str:
    """Markdown: one headline row (group means and their average, percent with one decimal),
    then one row per task with its Wilson 95 % interval.

    Args:
        groups: group name (tier, suite) → its mean success in [0, 1] (``None``: no task).
        average: the unrounded headline average.
        tasks: task name → :meth:`TaskResult.to_json`.

    Keyword Args:
        name: the method cell of the headline row.
        labels: group name → column header (default: the name).
        task_label: ``(task, result) -> str`` of the task cell (default: the name).
        trials_header: header of the per-task trial count.
    """
    labels = labels or {}
    head = ["Method", *(labels.get(g, g) for g in groups), "Avg"]
    row = [name, *(_pct(mean) for mean in groups.values()), _pct(average)]
    lines = [
        "| " + " | ".join(head) + " |",
        "|" + "---|" * len(head),
        "| " + " | ".join(row) + " |",
        "",
        f"| Task | Success (%) | Wilson 95 % | {trials_header} | Crashed |",
        "|---|---|---|---|---|",
    ]
    for task, res in tasks.items():
        low, high = res["wilson95"]
        label = task if task_label is None else task_label(task, res)
        lines.append(
            f"| {label} | {_pct(res['success_rate'])} | [{_pct(low)}, {_pct(high)}] | "
            f"{res['episodes']} | {len(res['errors'])} |"
        )
    return "\n".join(lines) + "\n"


def render_policy_table(summary: Mapping[str, Any], *, name: str = "policy") -> str:
    """Markdown in the layout of the paper's Table 1 (percent, one decimal), then per-task rows
    with their Wilson 95 % intervals."""
    tiers = summary["tiers"]
    return render_success_table(
        {tier: tiers[tier]["mean"] for tier in tiers},
        summary["average"],
        summary["tasks"],
        name=name,
        labels=TIER_LABELS,
    )


def pool_task_results(
    per_seed: Sequence[Mapping[str, Mapping[str, Any]]],
) -> dict[str, dict[str, Any]]:
    """Per-task outcomes pooled over seeds: successes and episodes summed, the rate and its Wilson
    95 % interval computed on the sums.

    Args:
        per_seed: one ``results.json["tasks"]`` mapping (task → :meth:`TaskResult.to_json`) per
            seed; a task missing from some seeds pools the seeds that have it.

    Returns:
        ``{task: {"episodes", "successes", "success_rate", "wilson95", "errors", "seeds"}}`` in the
        first seed's task order (then tasks only later seeds have); ``errors`` counts the crashed
        episodes, ``seeds`` how many seeds evaluated the task.
    """
    order: list[str] = []
    for tasks in per_seed:
        order += [t for t in tasks if t not in order]
    pooled: dict[str, dict[str, Any]] = {}
    for task in order:
        entries = [tasks[task] for tasks in per_seed if task in tasks]
        successes = sum(int(e["successes"]) for e in entries)
        episodes = sum(int(e["episodes"]) for e in entries)
        pooled[task] = {
            "episodes": episodes,
            "successes": successes,
            "success_rate": successes / episodes if episodes else math.nan,
            "wilson95": list(wilson_interval(successes, episodes)),
            "errors": sum(len(e.get("errors", ())) for e in entries),
            "seeds": len(entries),
        }
    return pooled


def pool_common_seeds(
    results: Mapping[int, Mapping[str, Mapping[str, Any]]],
    policy: str,
    baseline: str = "action_only",
) -> tuple[list[int], dict[str, dict[str, Any]], dict[str, dict[str, Any]]]:
    """The seeds holding both ``policy`` and ``baseline``, and the two policies' per-task outcomes
    pooled over those seeds alone (:func:`pool_task_results`): a paired comparison compares the
    same seeds, never one policy's three with another's two.

    Args:
        results: ``{seed: {policy: results.json}}``.
        policy: the policy compared.
        baseline: the policy it is compared with. Defaults to ``"action_only"``.

    Returns:
        ``(seeds, pooled policy, pooled baseline)``, the seeds sorted (none: two empty pools).
    """
    common = sorted(
        s for s, by_policy in results.items() if policy in by_policy and baseline in by_policy
    )
    return (
        common,
        pool_task_results([results[s][policy]["tasks"] for s in common]),
        pool_task_results([results[s][baseline]["tasks"] for s in common]),
    )


def paired_task_differences(
    rates: Mapping[str, float], baseline: Mapping[str, float]
) -> dict[str, Any]:
    """Per-task success differences ``rates − baseline`` on the tasks both evaluated.

    Args:
        rates: task → success rate of the policy.
        baseline: task → success rate of the baseline (the action-only policy).

    Returns:
        ``{"tasks": n, "mean_difference": float (NaN for no common task), "t95": (low, high),
        "better": int, "worse": int, "tied": int}``: the mean over the common tasks of the
        differences, its 95 % t-interval over the tasks (:func:`~dlam.eval.stats.mean_t95`; NaN
        bounds below two tasks) and how many tasks the policy is above, below and level with the
        baseline.
    """
    diffs = [rates[t] - baseline[t] for t in rates if t in baseline]
    _, low, high = mean_t95(diffs)
    return {
        "tasks": len(diffs),
        "mean_difference": sum(diffs) / len(diffs) if diffs else math.nan,
        "t95": (low, high),
        "better": sum(d > 0 for d in diffs),
        "worse": sum(d < 0 for d in diffs),
        "tied": sum(d == 0 for d in diffs),
    }


def paired_comparison(
    results: Mapping[int, Mapping[str, Mapping[str, Any]]],
    policy: str,
    baseline: str = "action_only",
) -> dict[str, Any]:
    """``policy`` against ``baseline`` on the seeds holding both: their per-task success rates
    pooled over those seeds (:func:`pool_common_seeds`) and the paired differences over the tasks
    both evaluated (:func:`paired_task_differences`).

    Args:
        results: ``{seed: {policy: results.json}}``.
        policy: the policy compared.
        baseline: the policy it is compared with. Defaults to ``"action_only"``.

    Returns:
        The keys of :func:`paired_task_differences` and ``"seeds"`` (the common seeds, sorted),
        ``"rates"`` and ``"baseline_rates"`` (task → pooled success rate of each).
    """
    seeds, pooled, base = pool_common_seeds(results, policy, baseline)
    rates = {t: e["success_rate"] for t, e in pooled.items()}
    baseline_rates = {t: e["success_rate"] for t, e in base.items()}
    return {
        "seeds": seeds,
        "rates": rates,
        "baseline_rates": baseline_rates,
        **paired_task_differences(rates, baseline_rates),
    }
