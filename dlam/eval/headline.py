"""``docs/results/headline.json``: the machine-readable headline of the results store.

Built from the same files as ``docs/RESULTS.md`` (the store ``docs/results/<name>/`` and the
experiment configs): one ``pretrain`` block per pretrain experiment with results and one
``transfer`` block per policy experiment with results, each naming the RESULTS.md section it comes
from. Fractions are in [0, 1], PSNR gaps in dB, and a value that was not measured is ``null``.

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
  for reports written before it was measured). ``rho`` is the model's ρ
  (``metrics.json["model"]["rho"]``).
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
  written before labelling measured it).
"""

from __future__ import annotations

import json
import math
import statistics
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from dlam.eval.results_doc import Benchmark, Metrics, load_benchmark, load_policy_store
from dlam.experiments import Experiment, load_experiments
from dlam.training.checkpoint import CHECKPOINTS_DIR

__all__ = [
    "HEADLINE_FILE",
    "VARIANT_FIELDS",
    "build_headline",
    "demos_per_task",
    "departures",
    "headline_json",
    "pretrain_block",
    "render_matched",
    "transfer_block",
]

#: The file name, in the results store.
HEADLINE_FILE = "headline.json"
#: The model's configuration groups whose overrides are departures from the paper's presets.
_MODEL_GROUPS = ("model.", "model_size.")


def _at(*path: str) -> Callable[[Metrics], Any]:
    """A getter of the nested entry ``path`` of a metrics dict (``None`` where any key is
    missing)."""

    def get(metrics: Metrics) -> Any:
        value: Any = metrics
        for key in path:
            if not isinstance(value, Mapping) or key not in value:
                return None
            value = value[key]
        return value

    return get


#: Each headline field of a variant and where ``metrics.json`` holds it (``None``: not measured).
VARIANT_FIELDS: dict[str, Callable[[Metrics], Any]] = {
    "gap_zero_db": _at("informativeness", "gap_zero_db_mean"),
    "gap_other_db": _at("informativeness", "gap_shuffled_db_mean"),
    "r_comp_3k5k": _at("bands", "3k-5k", "r_comp"),
    "r_comp_operator_3k5k": _at("bands", "3k-5k", "r_comp_operator"),
    "r_rev_1k2k": _at("bands", "1k-2k", "r_rev"),
    "direct_psnr_3k5k": _at("bands", "3k-5k", "direct_psnr"),
    "cumulative_psnr_3k5k": _at("bands", "3k-5k", "cumulative_psnr"),
    "copy_psnr_3k5k": _at("bands", "3k-5k", "copy_source_psnr"),
    "sigma_mean": _at("variance", "sigma", "mean"),
    "sigma_std_across_transitions": _at("variance", "sigma", "std_across_transitions"),
    "sigma_std_across_dims": _at("variance", "sigma", "std_across_dims"),
    "rho": _at("model", "rho"),
}


def _finite(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def _seed_mean(values: Sequence[Any]) -> float | None:
    """The mean of ``values`` (one per seed), ``None`` unless every one is a finite number."""
    if not values or not all(_finite(v) for v in values):
        return None
    return statistics.fmean(float(v) for v in values)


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


def _provenance(info: Mapping[str, Any], title: str) -> dict[str, Any]:
    return {"section": title, "commit": info.get("commit"), "dirty": info.get("dirty")}


def pretrain_block(bench: Benchmark, experiment: Experiment) -> dict[str, Any]:
    """The headline of one pretrain experiment: section, provenance, seeds, departures and, per
    variant present in every seed, the seed means of :data:`VARIANT_FIELDS`."""
    variants = {
        v: {
            name: _seed_mean([get(s.metrics[v]) for s in bench.seeds])
            for name, get in VARIANT_FIELDS.items()
        }
        for v in bench.variants
    }
    return {
        **_provenance(bench.run_info, experiment.title),
        "seeds": [s.seed for s in bench.seeds],
        "departures": departures(experiment),
        "variants": variants,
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
    return _seed_mean([v.get("gap_zero_db") for v in views.values()])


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
        **_provenance(info, experiment.title),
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
        per_seed = [r["task_mean"] if r and _finite(r["task_mean"]) else None for r in results]
        encoders = [_encoder_run(r.get("encoder")) if r else None for r in results]
        out["policies"][p] = {
            "encoder": encoders[0] if len(set(encoders)) == 1 else encoders,
            "encoder_gap_db_at_label_gap": _seed_mean(
                [_label_gap(r.get("encoder")) if r else None for r in results]
            ),
            "success": _seed_mean(per_seed),
            "success_per_seed": per_seed,
            "episodes": sum(t["episodes"] for r in results if r for t in r["tasks"].values()),
        }
    return out


def _started(block_info: Mapping[str, Any]) -> str:
    return str(block_info.get("started") or "")


def build_headline(
    store: str | Path, experiments: Sequence[Experiment] | None = None
) -> dict[str, Any]:
    """The headline dict of the results store, in the layout of ``docs/results/headline.json``
    (see the module docstring).

    Args:
        store: the results store (``docs/results``).
        experiments: defaults to :func:`~dlam.experiments.load_experiments`; experiments without
            results in the store are left out.
    """
    store = Path(store)
    if experiments is None:
        experiments = load_experiments()
    pretrain: dict[str, Any] = {}
    transfer: dict[str, Any] = {}
    infos: list[Mapping[str, Any]] = []
    for experiment in experiments:
        folder = store / experiment.name
        if not (folder / "run_info.json").is_file() or not any(folder.glob("seed*.json")):
            continue
        if experiment.kind == "pretrain":
            bench = load_benchmark(folder)
            pretrain[experiment.name] = pretrain_block(bench, experiment)
            infos.append(bench.run_info)
        elif experiment.kind == "policy":
            info, seeds = load_policy_store(folder)
            transfer[experiment.name] = transfer_block(info, seeds, experiment, experiments)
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
