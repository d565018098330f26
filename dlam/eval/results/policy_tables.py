"""A policy experiment's section: success per tier or suite, per task with Wilson intervals,
per seed, the paired per-task differences from action-only, and the cost."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from dlam.eval.libero_protocol import SUITE_LABELS
from dlam.eval.policy_protocol import paired_comparison, pool_task_results
from dlam.eval.results.cells import (
    by_thread_count,
    seed_cell,
    thread_count_cell,
    threads_cell,
)
from dlam.eval.results.store import is_finite
from dlam.eval.tables import fmt, markdown_table

__all__ = ["label_time_table", "policy_tables"]

_TIERS = (("easy", "Easy"), ("medium", "Med"), ("hard", "Hard"), ("very_hard", "V-Hard"))


def _percent_cell(values: Sequence[float | None]) -> str:
    return seed_cell([100 * v for v in values if v is not None], 1)


def _seeds_text(seeds: Sequence[int]) -> str:
    listed = ", ".join(str(s) for s in seeds)
    return f"seed {listed}" if len(seeds) == 1 else f"seeds {listed}, pooled"


def _protocol_line(
    result: Mapping[str, Any], seeds: Sequence[int], held: Mapping[str, Sequence[int]]
) -> str:
    """What the evaluation of ``result`` (a results.json) ran, in words, and how the per-task
    table reads (one seed's outcomes, or several seeds' pooled: each policy over the seeds that
    hold it, ``held``, named where they differ)."""
    head = f"Protocol `{result['protocol']}` (env preset `{result['env_preset']}`): "
    if result.get("benchmark") == "libero":
        states = result["init_states"]
        limits = ", ".join(f"{k} {v}" for k, v in result["max_episode_steps"].items())
        head += (
            f"{result['trials_per_task']} trials per task from init states {states[0]}-"
            f"{states[-1]}, at most {limits} steps after a {result['num_steps_wait']}-step "
            f"wait"
        )
    else:
        head += (
            f"{result['episodes_per_task']} episodes per task, at most "
            f"{result['max_episode_steps']} steps"
        )
    which = _seeds_text(seeds)
    if any(list(h) != list(seeds) for h in held.values()):
        which += " over the seeds holding each policy: " + "; ".join(
            f"{p} {', '.join(str(s) for s in h)}" for p, h in held.items()
        )
    return (
        f"{head}, re-planning every {result['replan_every']} steps. Per task ({which}): "
        "success % [Wilson 95 % interval] (successes/episodes)."
    )


def _task_cell(entry: Mapping[str, Any] | None) -> str:
    """``success % [Wilson 95 %] (successes/episodes[, n crashed])`` of one task's outcomes."""
    if entry is None:
        return "n/a"
    lo, hi = entry["wilson95"]
    errors = entry["errors"]
    crashed = len(errors) if isinstance(errors, list) else int(errors)
    note = f", {crashed} crashed" if crashed else ""
    return (
        f"{100 * entry['success_rate']:.0f} [{100 * lo:.0f}, {100 * hi:.0f}] "
        f"({entry['successes']}/{entry['episodes']}{note})"
    )


def _seed_tables(
    seeds: dict[int, dict[str, Any]], policies: list[str]
) -> tuple[list[str], list[str]]:
    """With several seeds: each policy's task-mean success per seed and its mean ± sample std;
    then per-task success pooled over seeds and the paired per-task differences from action_only
    (:func:`_paired_parts`)."""
    order = sorted(seeds)
    per_seed_rows = []
    pooled: dict[str, dict[str, dict[str, Any]]] = {}
    for p in policies:
        means = [
            seeds[s]["results"][p]["task_mean"] if p in seeds[s]["results"] else None for s in order
        ]
        per_seed_rows.append(
            [p, *(fmt(100 * m, 1) if m is not None else "n/a" for m in means), _percent_cell(means)]
        )
        pooled[p] = pool_task_results(
            [seeds[s]["results"][p]["tasks"] for s in order if p in seeds[s]["results"]]
        )
    tasks = list(pooled[policies[0]])
    by_seed = [
        "Task-mean success per seed (%):",
        markdown_table(["policy", *(f"seed {s}" for s in order), "mean ± std"], per_seed_rows),
    ]
    task_rows = [[t, *(_task_cell(pooled[p].get(t)) for p in policies)] for t in tasks]
    parts = [markdown_table(["task"] + policies, task_rows)]
    results = {s: seeds[s]["results"] for s in order}
    return by_seed, parts + _paired_parts(results, policies)


def _paired_parts(
    results: Mapping[int, Mapping[str, Mapping[str, Any]]], policies: Sequence[str]
) -> list[str]:
    """With action_only and another policy: each other policy's per-task success minus
    action_only's, both pooled over the seeds that hold the two
    (:func:`~dlam.eval.policy_protocol.paired_comparison`), then per policy the mean of those
    differences over the tasks both evaluated with its 95 % t-interval over tasks and how many
    tasks it is above, below and level with action_only; nothing otherwise.

    Args:
        results: ``{seed: {policy: results.json}}``.
        policies: the policies, in table order.
    """
    baseline = "action_only"
    others = [p for p in policies if p != baseline]
    if not others or not any(baseline in by_policy for by_policy in results.values()):
        return []
    compared = {p: paired_comparison(results, p, baseline) for p in others}
    seed_sets = {tuple(c["seeds"]) for c in compared.values()}
    if len(seed_sets) == 1:
        which = _seeds_text(next(iter(seed_sets)))
    else:
        which = "each policy and action_only pooled over the seeds both hold: " + "; ".join(
            f"{p} {_seeds_text(c['seeds']) if c['seeds'] else 'no seed'}"
            for p, c in compared.items()
        )

    def cell(p: str, task: str) -> str:
        rate = compared[p]["rates"].get(task)
        reference = compared[p]["baseline_rates"].get(task)
        if rate is None or reference is None or not (is_finite(rate) and is_finite(reference)):
            return "n/a"
        return fmt(100 * (rate - reference), 1, signed=True)

    tasks = list(dict.fromkeys(t for c in compared.values() for t in c["baseline_rates"]))
    task_rows = [[t, *(cell(p, t) for p in others)] for t in tasks]
    rows = []
    for p, d in compared.items():
        mean, (low, high) = d["mean_difference"], d["t95"]
        interval = (
            f"[{fmt(100 * low, 1, signed=True)}, {fmt(100 * high, 1, signed=True)}]"
            if is_finite(low)
            else "n/a"
        )
        rows.append(
            [
                p,
                ", ".join(str(s) for s in d["seeds"]) or "none",
                str(d["tasks"]),
                fmt(100 * mean, 1, signed=True) if is_finite(mean) else "n/a",
                interval,
                str(d["better"]),
                str(d["worse"]),
                str(d["tied"]),
            ]
        )
    return [
        f"Per-task success minus {baseline}'s ({which}), percentage points:",
        markdown_table(["task", *(f"{p} − {baseline}" for p in others)], task_rows),
        f"Paired over tasks: the mean of the per-task differences from {baseline} with its 95 % "
        "t-interval (tasks as the sample, n − 1 degrees of freedom), and the tasks above, below "
        f"and level with {baseline}, on the seeds both hold:",
        markdown_table(
            [
                "policy",
                "seeds",
                "tasks",
                "mean difference",
                "95 % t-interval",
                "better",
                "worse",
                "tied",
            ],
            rows,
        ),
    ]


def label_time_table(seeds: Mapping[int, Mapping[str, Any]], policies: Sequence[str]) -> str:
    """Per joint policy, its encoder at the label gap: the gap (frames) and, per view, decoding
    with the true z against z = 0 and against another pair's z (dB, across seeds, from each
    policy's ``encoder`` record: the labelling's informativeness); ``""`` when no policy's
    record holds one (labels made before it was measured, or action-only alone)."""
    records = {
        p: [r for s in seeds.values() if (r := s["results"].get(p, {}).get("encoder"))]
        for p in policies
    }
    views = list(
        dict.fromkeys(
            view for rs in records.values() for r in rs for view in r.get("informativeness") or {}
        )
    )
    if not views:
        return ""

    def values(rs: Sequence[Mapping[str, Any]], view: str, key: str) -> list[Any]:
        """``key`` of ``view``'s informativeness in each record that measured it."""
        entries = (((r.get("informativeness") or {}).get(view) or {}).get(key) for r in rs)
        return [v for v in entries if v is not None]

    def gaps(rs: Sequence[Mapping[str, Any]], view: str, key: str) -> str:
        return seed_cell(values(rs, view, key), 2, signed=True)

    def collapsed(rs: Sequence[Mapping[str, Any]], view: str) -> str:
        known = values(rs, view, "collapsed")
        return f"{sum(known)}/{len(known)}" if known else "n/a"

    header = ["policy", "label gap"] + [
        f"{view}: {what}"
        for view in views
        for what in ("true z − z=0", "true z − other z", "collapsed")
    ]
    rows = [
        [p, ", ".join(sorted({str(r.get("label_gap", "n/a")) for r in rs}))]
        + [
            cell
            for view in views
            for cell in (
                gaps(rs, view, "gap_zero_db"),
                gaps(rs, view, "gap_shuffled_db"),
                collapsed(rs, view),
            )
        ]
        for p, rs in records.items()
        if rs
    ]
    return markdown_table(header, rows)


_COST_TITLE = (
    "Cost per run over the seeds (mean ± std over the runs timed; runs at different thread "
    "counts apart):"
)


def _cost_table(
    seeds: Mapping[int, Mapping[str, Any]], policies: Sequence[str]
) -> tuple[list[str], list[list[str]]]:
    """The header and rows of the cost table: per policy, the training's wall time and samples/s
    (runs at different thread counts apart, :func:`~dlam.eval.results.cells.thread_count_cell`)
    and the evaluation's wall time and episodes/min, each ``mean ± std`` over the seeds that
    timed it; ``seeds`` counts the seeds holding the policy."""
    with_threads = any("threads" in facts for s in seeds.values() for facts in s["runs"].values())
    rows = []
    for p in policies:
        held = [seeds[s] for s in sorted(seeds) if p in seeds[s]["results"]]
        runs = [s["runs"].get(p, {}) for s in held]
        trained = [facts for facts in runs if facts.get("wall_s")]
        threads = [f.get("threads", f.get("made", {}).get("threads")) for f in trained]
        by_count = by_thread_count(trained, threads)
        evaluated = [
            (
                facts["eval_wall_s"] / 60,
                sum(t["episodes"] for t in s["results"][p]["tasks"].values()),
            )
            for s, facts in zip(held, runs, strict=True)
            if facts.get("eval_wall_s")
        ]
        steps = {str(f["steps"]) for f in runs if "steps" in f}
        batches = {str(f["batch_size"]) for f in runs if "batch_size" in f}
        rows.append(
            [
                p,
                str(len(held)),
                ", ".join(sorted(steps)) or "n/a",
                ", ".join(sorted(batches)) or "n/a",
                *([threads_cell(threads)] if with_threads else []),
                thread_count_cell(by_count, lambda f: f["wall_s"] / 60),
                thread_count_cell(
                    by_count, lambda f: f["steps"] * f["batch_size"] / f["wall_s"], 0
                ),
                seed_cell([minutes for minutes, _ in evaluated], 1),
                seed_cell([episodes / minutes for minutes, episodes in evaluated], 1),
            ]
        )
    header = [
        "policy",
        "seeds",
        "steps",
        "batch",
        *(["training threads"] if with_threads else []),
        "training (min)",
        "training samples/s",
        "evaluation (min)",
        "episodes/min",
    ]
    return header, rows


def policy_tables(seeds: dict[int, dict[str, Any]], *, collapsed: dict[str, str]) -> str:
    """The paper's Table 1 layout (MetaWorld: success % per tier and their macro average) or
    Table 2 layout (LIBERO: per suite and their average; suites not evaluated are ``n/a``) for
    every policy, then per-task success with the Wilson 95 % interval: of the one seed, or with
    several seeds, pooled over them after a table of each policy's task-mean success per seed
    (and its mean ± sample std); then, with action_only and another policy, the paired per-task
    differences from action_only (per task, and their mean over tasks with a 95 % t-interval and
    the tasks better, worse and level); last the cost of each policy's runs (:func:`_cost_table`).

    Args:
        seeds: ``{seed: {"results": {policy: results.json}, "runs": {policy: facts}}}``.
        collapsed: ``{policy: note}`` on the encoder behind each latent stream.
    """
    first = seeds[min(seeds)]
    # every policy of any seed (a seed may hold some of them: sessions make policies apart)
    policies = list(dict.fromkeys(p for s in sorted(seeds) for p in seeds[s]["results"]))
    r0 = first["results"][next(iter(first["results"]))]
    if r0.get("benchmark") == "libero":
        group_key, average = "suites", "Avg"
        groups = [(suite, SUITE_LABELS.get(suite, suite)) for suite in r0["suites"]]
    else:
        group_key, average, groups = "tiers", "Avg (tiers)", list(_TIERS)
    header = ["policy", "encoder latent"] + [t for _, t in groups] + [average, "task mean"]
    rows = []
    for p in policies:
        per_seed = [s["results"][p] for s in seeds.values() if p in s["results"]]
        rows.append(
            [p, collapsed.get(p, "none" if p == "action_only" else "n/a")]
            + [_percent_cell([r[group_key][key]["mean"] for r in per_seed]) for key, _ in groups]
            + [
                _percent_cell([r["average"] for r in per_seed]),
                _percent_cell([r["task_mean"] for r in per_seed]),
            ]
        )
    by_seed: list[str] = []
    if len(seeds) > 1:
        by_seed, per_task = _seed_tables(seeds, policies)
    else:
        tasks = list(first["results"][policies[0]]["tasks"])
        task_rows = [
            [task, *(_task_cell(first["results"][p]["tasks"].get(task)) for p in policies)]
            for task in tasks
        ]
        per_task = [markdown_table(["task"] + policies, task_rows)]
        per_task += _paired_parts({s: seeds[s]["results"] for s in seeds}, policies)
    cost_header, cost = _cost_table(seeds, policies)
    label_time = label_time_table(seeds, policies)
    label_parts = (
        [
            "The encoders at the label gap (the labelling's own measurement on a seeded subset "
            "of the labelled pairs, dB; collapsed: seeds whose labelling found the latent unused):",
            label_time,
        ]
        if label_time
        else []
    )
    return "\n\n".join(
        [
            markdown_table(header, rows),
            *label_parts,
            *by_seed,
            _protocol_line(
                r0,
                sorted(seeds),
                {p: [s for s in sorted(seeds) if p in seeds[s]["results"]] for p in policies},
            ),
            *per_task,
            *([_COST_TITLE] if len(seeds) > 1 else []),
            markdown_table(cost_header, cost),
        ]
    )
