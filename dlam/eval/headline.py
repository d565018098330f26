"""``docs/results/headline.json``: the machine-readable headline of the results store.

Built from the same files as ``docs/RESULTS.md`` and its pages (the store ``docs/results/<name>/``
and the experiment configs): one ``pretrain`` block per pretrain experiment with results and one
``transfer`` block per policy experiment with results, each naming the section it comes from
(``section``, its title) and the page that holds it (``page``, relative to the store). Fractions
are in [0, 1], PSNR gaps in dB, and a value that was not measured is ``null``. The headline
section at the top of RESULTS.md is rendered from this data alone (:func:`render_headline`).

How each value is read:

- ``commit``: the commit of the most recently started run (``run_info.json["started"]``) of any
  block; each block also carries its own runs' ``commit`` and ``dirty`` (uncommitted changes),
  since the blocks come from runs of different code.
- ``departures``: every ``model.*`` / ``model_size.*`` override among the experiment's
  pretraining overrides (``run.pretrain``, ``run.run_overrides``, then those every trained run of
  ``run.runs`` shares), in their order: the settings of the model that depart from the paper's
  presets (the variants' own presets and a run's own probe are the variants; budget and data are
  in the section).
- per variant: means over the listed seeds of the 3k–5k / 1k–2k band values and the span-mean
  gaps of ``metrics.json``; a value missing or not finite in any seed is ``null``. ``sigma_mean``
  and ``sigma_std_across_dims`` come from the variance report (σ averaged over the held-out k-gap
  transitions per dimension, then described across the K·d dimensions; ``null`` for point and
  fixed-σ variants, whose report measures no σ); ``sigma_std_across_transitions`` is each
  dimension's spread of σ over the held-out transitions, averaged over the dimensions (``null``
  for reports written before it was measured), ``log_var_std_across_transitions`` the same spread
  of the log-variance ℓ (``null`` likewise). ``rho`` is the model's ρ
  (``metrics.json["model"]["rho"]``). ``collapsed_seeds``: in how many of the seeds the
  evaluation flagged the variant's latent as collapsed. ``variance_moved`` and ``rho_moved``:
  whether σ and ρ moved from their initial values 1 and 0 by the rule of
  :func:`~dlam.eval.results.variance_moved` and :func:`~dlam.eval.results.rho_moved`
  (on the seed means above; ``null``: not measured).
- ``claims``: the paper's claims that the section checks, ``null`` where it checks none (no
  comparison, or every latent collapsed); each ``{"claim", "verdict", "seeds_better", "seeds"}``,
  the verdict one of ``holds``, ``partly``, ``fails``, ``not testable here`` (a claim about
  DLAM's learned variance or ρ where that did not move) and ``n/a``, and ``seeds_better`` the
  seeds in which the claim holds (a span claim: at every span; a band claim: DLAM better) of
  ``seeds`` (``null`` where nothing was compared).
- transfer: ``protocol``, ``episodes_per_task`` (LIBERO: trials per task) and ``policy_steps``
  (the training facts' steps) are the common value of every evaluation, or the list of the
  distinct values where they differ; ``tasks`` the first policy's tasks; ``demos_per_task`` the
  ``data.episodes_per_task`` of the collection (``run.collect``) that wrote the policies' data
  (``run.policy_data``, else ``policy_train``'s ``data_path``), when training used every
  episode (``split=null``), else ``null``;
  ``render_matched`` whether the evaluations rendered what the demonstrations were rendered with
  (:func:`render_matched`; ``null``: not recorded).
- per policy: ``success`` is the mean over seeds of the task mean (``results.json["task_mean"]``),
  ``success_per_seed`` the task means in seed order (``null`` for a seed without the policy),
  ``episodes`` all episodes of all seeds; ``encoder`` the pretraining run whose latents the
  policy learnt (one path, or one per seed, in seed order, where the seeds used different runs),
  and ``encoder_gap_db_at_label_gap`` the label-time gap over z = 0 of the encoder record
  (``labels.json["informativeness"]``, mean over views, then over seeds; ``null`` for labels
  written before labelling measured it); with an ``action_only`` policy, every other policy's
  ``vs_action_only``: ``seeds`` (those holding both policies: the comparison's), ``tasks`` (both
  evaluated), ``mean_difference`` (the mean over those tasks of its success minus action_only's,
  each pooled over those seeds alone), ``t95`` (that mean's 95 %
  t-interval over tasks, ``null`` bounds below two tasks) and the tasks ``better``, ``worse`` and
  ``tied``.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from dlam.eval.policy_protocol import paired_comparison
from dlam.eval.results import (
    VARIANT_FIELDS,
    VERDICTS,
    Benchmark,
    Page,
    claims,
    informative_variants,
    is_finite,
    load_benchmark,
    load_pages,
    load_policy_store,
    page_of,
    rho_moved,
    seed_mean,
    variance_moved,
)
from dlam.eval.tables import markdown_table
from dlam.experiments import Experiment, load_experiments
from dlam.experiments.run_info import merge_made
from dlam.training.checkpoint import CHECKPOINTS_DIR

__all__ = [
    "HEADLINE_FILE",
    "VARIANT_FIELDS",
    "build_headline",
    "demos_per_task",
    "departures",
    "headline_json",
    "pretrain_block",
    "render_headline",
    "render_matched",
    "transfer_block",
]

#: The file name, in the results store.
HEADLINE_FILE = "headline.json"
#: The model's configuration groups whose overrides are departures from the paper's presets.
_MODEL_GROUPS = ("model.", "model_size.")


def _common(values: Sequence[Any]) -> Any:
    """The one distinct value of ``values`` (``None`` for none), else the distinct values."""
    distinct: list[Any] = []
    for value in values:
        if value is not None and value not in distinct:
            distinct.append(value)
    if not distinct:
        return None
    return distinct[0] if len(distinct) == 1 else distinct


def departures(experiment: Experiment) -> list[str]:
    """The ``model.*`` / ``model_size.*`` overrides of the experiment's pretraining, in order:
    those of ``pretrain`` and ``run_overrides``, then those every run it trains gives itself
    (none for an experiment without a run).

    A run's own other model overrides are what the run (a named variant) probes, not a setting
    of the experiment."""
    run = experiment.run
    if run is None:
        return []
    common = [o for o in (*run.pretrain, *run.run_overrides) if o.startswith(_MODEL_GROUPS)]
    trained = [r.overrides for r in run.runs.values() if r.path is None]
    shared = [o for o in (trained[0] if trained else ()) if all(o in t for t in trained)]
    return common + [o for o in shared if o.startswith(_MODEL_GROUPS) and o not in common]


def _provenance(
    info: Mapping[str, Any], mades: Sequence[Mapping[str, Any] | None], title: str
) -> dict[str, Any]:
    """The section and the commits of the runs' code: those of every seed's or policy's
    ``made`` (one made without it, in an older store, was made by the store's ``info``)."""
    merged = merge_made([dict(made or info) for made in mades] or [dict(info)])
    return {"section": title, "commit": merged["commit"], "dirty": merged["dirty"]}


def pretrain_block(
    bench: Benchmark, experiment: Experiment, pages: Sequence[Page] = ()
) -> dict[str, Any]:
    """The headline of one pretrain experiment: section, page, provenance, seeds, departures,
    per variant present in every seed the seed means of :data:`VARIANT_FIELDS`, its collapse
    count and whether σ and ρ moved, and the claims its page checks."""
    variants = {}
    for v in bench.variants:
        fields = bench.field_means(v)
        variants[v] = {
            **fields,
            "collapsed_seeds": bench.collapsed_count(v),
            "variance_moved": variance_moved(fields),
            "rho_moved": rho_moved(fields),
        }
    checked = None
    if experiment.comparison and informative_variants(bench):
        checked = [
            {
                "claim": c.claim,
                "verdict": c.verdict,
                "seeds_better": c.seeds_better,
                "seeds": c.seeds,
            }
            for c in claims(bench)
        ]
    return {
        **_provenance(bench.run_info, [s.made for s in bench.seeds], experiment.title),
        "page": f"{page_of(experiment.name, pages)}.md",
        "seeds": [s.seed for s in bench.seeds],
        "departures": departures(experiment),
        "variants": variants,
        "claims": checked,
    }


def _encoder_run(record: Mapping[str, Any] | None) -> str | None:
    """The pretraining run folder of an encoder record (its checkpoint's run)."""
    if not record or not record.get("path"):
        return None
    path = Path(str(record["path"]))
    return str(path.parents[1] if path.parent.name == CHECKPOINTS_DIR else path)


def _label_gap(record: Mapping[str, Any] | None) -> float | None:
    """The mean over views of the label-time gap over z = 0 (``None`` when not measured)."""
    views = (record or {}).get("informativeness")
    if not isinstance(views, Mapping) or not views:
        return None
    return seed_mean([v.get("gap_zero_db") for v in views.values()])


def _run_of(experiment: Experiment, experiments: Sequence[Experiment]) -> Any:
    """The run definition that made ``experiment``'s results (its own or its ``made_by``'s)."""
    if experiment.run is not None:
        return experiment.run
    by_name = {e.name: e for e in experiments}
    maker = by_name.get(str(experiment.made_by))
    return maker.run if maker is not None else None


def _override(overrides: Sequence[str], key: str) -> str | None:
    values = [o.split("=", 1)[1] for o in overrides if o.split("=", 1)[0] == key]
    return values[-1] if values else None


def demos_per_task(experiment: Experiment, experiments: Sequence[Experiment]) -> int | None:
    """Collected episodes per task of the policies' data (``data.episodes_per_task`` of the
    experiment whose ``run.collect`` wrote the policies' training data: ``run.policy_data``, else
    the ``data_path`` of ``run.policy_train``), when training used every episode (``split=null``);
    ``None`` when any of that is not recorded."""
    run = _run_of(experiment, experiments)
    if run is None or _override(run.policy_train, "split") != "null":
        return None
    data = run.policy_data or _override(run.policy_train, "data_path")
    if data is None:
        return None
    for other in experiments:
        collect = other.run.collect if other.run is not None else None
        if collect and _override(collect, "data.path") == data:
            count = _override(collect, "data.episodes_per_task")
            return int(count) if count is not None else None
    return None


def render_matched(evaluations: Sequence[Mapping[str, Any]]) -> bool | None:
    """Whether every evaluation rendered the cameras and render settings its policy's
    demonstrations were rendered with: ``False`` when one recorded a mismatch
    (``results.json["render"]["mismatches"]``, an evaluation run with
    ``allow_render_mismatch=true``), ``None`` when one has no render record (evaluations made
    before it was checked: unknown), else ``True``."""
    records = [r.get("render") for r in evaluations]
    if any(record and record.get("mismatches") for record in records):
        return False
    if not records or any(not record for record in records):
        return None
    return True


def transfer_block(
    info: Mapping[str, Any],
    seeds: Mapping[int, Mapping[str, Any]],
    experiment: Experiment,
    experiments: Sequence[Experiment],
    pages: Sequence[Page] = (),
) -> dict[str, Any]:
    """The headline of one policy experiment from its store (``run_info.json`` and
    ``{seed: {"results": {policy: results.json}, "runs": {policy: facts}}}``)."""
    order = sorted(seeds)
    first = seeds[order[0]]["results"]
    policies: list[str] = []
    for s in order:
        policies += [p for p in seeds[s]["results"] if p not in policies]
    evaluations = [r for s in order for r in seeds[s]["results"].values()]
    facts = [f for s in order for f in seeds[s].get("runs", {}).values()]
    out: dict[str, Any] = {
        **_provenance(info, [f.get("made") for f in facts], experiment.title),
        "page": f"{page_of(experiment.name, pages)}.md",
        "protocol": _common([r.get("protocol") for r in evaluations]),
        "tasks": list(next(iter(first.values()))["tasks"]),
        "episodes_per_task": _common(
            [r.get("episodes_per_task", r.get("trials_per_task")) for r in evaluations]
        ),
        "seeds": order,
        "demos_per_task": demos_per_task(experiment, experiments),
        "policy_steps": _common([f.get("steps") for f in facts]),
        "render_matched": render_matched(evaluations),
        "policies": {},
    }
    for p in policies:
        results = [seeds[s]["results"].get(p) for s in order]
        per_seed = [r["task_mean"] if r and is_finite(r["task_mean"]) else None for r in results]
        encoders = [_encoder_run(r.get("encoder")) if r else None for r in results]
        out["policies"][p] = {
            "encoder": encoders[0] if len(set(encoders)) == 1 else encoders,
            "encoder_gap_db_at_label_gap": seed_mean(
                [_label_gap(r.get("encoder")) if r else None for r in results]
            ),
            "success": seed_mean(per_seed),
            "success_per_seed": per_seed,
            "episodes": sum(t["episodes"] for r in results if r for t in r["tasks"].values()),
        }
    if "action_only" in policies:
        results = {s: seeds[s]["results"] for s in order}
        for p in policies:
            if p == "action_only":
                continue
            paired = paired_comparison(results, p)
            out["policies"][p]["vs_action_only"] = {
                "seeds": paired["seeds"],
                "tasks": paired["tasks"],
                "mean_difference": paired["mean_difference"],
                "t95": list(paired["t95"]),
                "better": paired["better"],
                "worse": paired["worse"],
                "tied": paired["tied"],
            }
    return out


def _started(block_info: Mapping[str, Any]) -> str:
    return str(block_info.get("started") or "")


def build_headline(
    store: str | Path,
    experiments: Sequence[Experiment] | None = None,
    pages: Sequence[Page] | None = None,
) -> dict[str, Any]:
    """The headline dict of the results store, in the layout of ``docs/results/headline.json``
    (see the module docstring).

    Args:
        store: the results store (``docs/results``).
        experiments: defaults to :func:`~dlam.experiments.load_experiments`; experiments without
            results in the store are left out.
        pages: the shared pages; defaults to :func:`~dlam.eval.results.load_pages`.
    """
    store = Path(store)
    if experiments is None:
        experiments = load_experiments()
    if pages is None:
        pages = load_pages()
    pretrain: dict[str, Any] = {}
    transfer: dict[str, Any] = {}
    infos: list[Mapping[str, Any]] = []
    for experiment in experiments:
        folder = store / experiment.name
        if not (folder / "run_info.json").is_file() or not any(folder.glob("seed*.json")):
            continue
        if experiment.kind == "pretrain":
            bench = load_benchmark(folder)
            pretrain[experiment.name] = pretrain_block(bench, experiment, pages)
            infos.append(bench.run_info)
        elif experiment.kind == "policy":
            info, seeds = load_policy_store(folder)
            transfer[experiment.name] = transfer_block(info, seeds, experiment, experiments, pages)
            infos.append(info)
    latest = max(infos, key=_started, default={})
    return {"commit": latest.get("commit"), "pretrain": pretrain, "transfer": transfer}


def _nulls(value: Any) -> Any:
    """``value`` with every non-finite float replaced by ``None`` (JSON has no NaN)."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, Mapping):
        return {k: _nulls(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_nulls(v) for v in value]
    return value


def _dumps(value: Any, depth: int) -> str:
    """JSON of ``value``: mappings one key a line, indented by two spaces per level; lists of
    scalars on one line."""
    pad, inner = "  " * depth, "  " * (depth + 1)
    if isinstance(value, Mapping) and value:
        items = [f"{inner}{json.dumps(k)}: {_dumps(v, depth + 1)}" for k, v in value.items()]
        return "{\n" + ",\n".join(items) + f"\n{pad}}}"
    if isinstance(value, list) and any(isinstance(v, Mapping | list) for v in value):
        items = [f"{inner}{_dumps(v, depth + 1)}" for v in value]
        return "[\n" + ",\n".join(items) + f"\n{pad}]"
    return json.dumps(value, allow_nan=False, ensure_ascii=False)


def headline_json(headline: Mapping[str, Any]) -> str:
    """The text of ``headline.json``: indented JSON (lists of scalars on one line), non-finite
    numbers as ``null``, a final newline."""
    return _dumps(_nulls(headline), 0) + "\n"


# --- the headline section of RESULTS.md ---------------------------------------------------------
def _of(k: int, n: int) -> str:
    return f"{k} of {n} seed{'s' if n != 1 else ''}"


def _latent_cell(block: Mapping[str, Any]) -> str:
    """Which variants' latents are used and which collapsed, each with in how many seeds."""
    n = len(block["seeds"])
    by_count: dict[int, list[str]] = {}
    for name, fields in block["variants"].items():
        by_count.setdefault(int(fields["collapsed_seeds"]), []).append(name)
    parts = []
    for count in sorted(by_count):
        names = ", ".join(by_count[count])
        if count == 0:
            parts.append(f"used in {_of(n, n)}: {names}")
        else:
            parts.append(f"collapsed in {_of(count, n)}: {names}")
    return "; ".join(parts)


def _moved_cell(block: Mapping[str, Any]) -> str:
    """The full DLAM's "σ moved / ρ moved"; on a page without a ``dlam`` run (a study of dlam
    settings), in how many of the runs that learn them each moved, and which."""
    variants = block["variants"]
    dlam = variants.get("dlam")

    def word(value: bool | None) -> str:
        return "n/a" if value is None else ("yes" if value else "no")

    if dlam is not None:
        return f"{word(dlam['variance_moved'])} / {word(dlam['rho_moved'])}"
    parts = []
    for symbol, key in (("σ", "variance_moved"), ("ρ", "rho_moved")):
        measured = [name for name, v in variants.items() if v.get(key) is not None]
        moved = [name for name in measured if variants[name][key]]
        parts.append(
            f"{symbol} in {len(moved)} of {len(measured)} runs"
            + (f" ({', '.join(moved)})" if moved else "")
        )
    return "; ".join(parts)


def _claims_cell(block: Mapping[str, Any]) -> str:
    """How many of the page's claims hold, partly hold, fail or are not testable, each with in
    how many seeds it holds (a span claim: at every span; a band claim: better)."""
    checked = block.get("claims")
    if not checked:
        return "not checked on this page"
    parts = []
    for verdict in VERDICTS:
        these = [c for c in checked if c["verdict"] == verdict]
        if not these:
            continue
        if verdict in ("not testable here", "n/a"):
            parts.append(f"{verdict}: {len(these)}")
            continue
        seeds: dict[tuple[int, int], int] = {}
        for c in these:
            key = (int(c["seeds_better"]), int(c["seeds"]))
            seeds[key] = seeds.get(key, 0) + 1
        counts = sorted(seeds.items(), key=lambda item: (-item[0][0], item[0][1]))
        if len(counts) == 1:
            detail = f"in {_of(*counts[0][0])}"
        else:
            detail = ", ".join(f"{count} in {_of(k, n)}" for (k, n), count in counts)
        parts.append(f"{verdict}: {len(these)} ({detail})")
    return "; ".join(parts)


def _percent(value: float | None) -> str:
    return "n/a" if value is None else f"{100 * value:.1f} %"


def _policies_cell(block: Mapping[str, Any]) -> str:
    """Each policy's task-mean success (seed mean), with the seeds and their values."""
    seeds = block["seeds"]
    listed = ", ".join(str(s) for s in seeds)
    cells = []
    for name, policy in block["policies"].items():
        per_seed = ", ".join(_percent(v) for v in policy["success_per_seed"])
        which = f"seed {listed}" if len(seeds) == 1 else f"seeds {listed}: {per_seed}"
        cells.append(f"{name} {_percent(policy['success'])} ({which})")
    return "; ".join(cells)


def render_headline(headline: Mapping[str, Any], *, link: Callable[[str], str]) -> str:
    """The headline section of ``docs/RESULTS.md``, from the headline dict alone (the data of
    ``headline.json``): one row per pretraining benchmark with a page of its own (the latent used
    or collapsed, whether DLAM's σ and ρ moved, the count of the paper's claims by verdict), a
    line on the pages that gather the others, and one row per transfer experiment.

    Args:
        headline: as :func:`build_headline` returns it (or ``headline.json`` read back).

    Keyword Args:
        link: the link to a page of the store from the document (``"synthetic.md"`` →
            ``"results/synthetic.md"``).

    Returns:
        the section's markdown, or ``""`` when the headline holds no experiment.
    """
    pretrain, transfer = headline["pretrain"], headline["transfer"]
    if not pretrain and not transfer:
        return ""
    parts = [
        "## Headline",
        "Rendered from [`headline.json`]("
        + link(HEADLINE_FILE)
        + "), computed from the same metrics files as the pages' tables. Latent: collapsed where "
        "decoding with z = 0 does as well as with the true z. σ / ρ moved: whether the full "
        "DLAM's learned variance and ρ left their initial values (on a study of dlam settings: in "
        "how many of its runs; the rule is on each page; a claim about one that did not move is "
        "not testable here). Claims: the paper's claims "
        "checked on the page, by verdict, with in how many seeds each holds.",
    ]
    own = {k: b for k, b in pretrain.items() if b["page"] == f"{k}.md"}
    if own:
        rows = [
            [
                f"[{name}]({link(block['page'])})",
                _latent_cell(block),
                _moved_cell(block),
                _claims_cell(block),
            ]
            for name, block in own.items()
        ]
        header = ["pretraining", "latent", "σ / ρ moved", "the paper's claims"]
        parts.append(markdown_table(header, rows))
    gathered: dict[str, int] = {}
    for name, block in pretrain.items():
        if name not in own:
            gathered[block["page"]] = gathered.get(block["page"], 0) + 1
    for page, count in gathered.items():
        label = page.removesuffix(".md")
        plural = "s" if count != 1 else ""
        parts.append(f"{count} more pretraining experiment{plural}: [{label}]({link(page)}).")
    if transfer:
        rows = []
        for name, block in transfer.items():
            matched = block.get("render_matched")
            rows.append(
                [
                    f"[{name}]({link(block['page'])})",
                    "not recorded" if matched is None else ("yes" if matched else "no"),
                    str(block.get("demos_per_task") or "n/a"),
                    str(block.get("episodes_per_task") or "n/a"),
                    _policies_cell(block),
                ]
            )
        header = [
            "transfer",
            "cameras matched",
            "demos / task",
            "episodes / task",
            "task-mean success",
        ]
        parts.append(markdown_table(header, rows))
    return "\n\n".join(parts)
