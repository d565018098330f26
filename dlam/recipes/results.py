"""Regenerate ``docs/RESULTS.md`` from metrics files.

Two steps, both run by default::

    python -m dlam.recipes.results                 # gather runs/results into docs/results, render
    python -m dlam.recipes.results --no-gather     # render from the committed store only

*Gather* reads the experiment folders that ``dlam-experiment <name>`` writes
(``runs/results/<bench>/``: ``run_info.json``, ``seed<s>/<variant>/`` pretraining runs,
``seed<s>/compare/comparison.json``; policies: ``seed<s>/<policy>/eval/results.json``) and writes
the compact store that is committed (``docs/results/<bench>/``: ``run_info.json``,
``seed<s>.json`` with each seed's provenance, the first seed's figures); seeds of the store
that the folder lacks (made in an earlier session, whose run folders are gone) are kept when they
were made with the same settings, precision and data (the datasets' digests), and refused
otherwise; a policy store merges policy by policy. *Render* builds, from
the store alone (so everything can be regenerated without rerunning anything), the
machine-readable headline
(``docs/results/headline.json``, :mod:`dlam.eval.headline`), the document (its introduction, the
headline rendered from that JSON, the contents and the notes) and its pages: one per experiment,
``docs/results/<name>.md``, except the experiments that a shared page of
``dlam/configs/experiment/_pages.yaml`` gathers (the appendix of probes). A generated page that
is no longer produced is deleted. No number in the document is typed: the prose of
``docs/results/notes.md`` is included verbatim and carries none.

Which experiments there are, their order, titles and prose, and the document's title and
introduction are data: one config file per experiment under ``dlam/configs/experiment/`` and its
``_document.yaml`` (:func:`dlam.experiments.load_experiments`,
:func:`~dlam.experiments.load_document`).
"""

from __future__ import annotations

import argparse
import csv
import functools
import json
import os
import shutil
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from omegaconf import OmegaConf

from dlam.configs.presets import departures_markdown, load_preset, preset_names
from dlam.eval.headline import HEADLINE_FILE, build_headline, headline_json, render_headline
from dlam.eval.results import (
    Benchmark,
    Page,
    load_benchmark,
    load_pages,
    load_policy_store,
    page_of,
    policy_tables,
    provenance_lines,
    render_benchmark,
    threads_cell,
)
from dlam.experiments import Document, Experiment, load_document, load_experiments
from dlam.experiments.run_info import (
    PROVENANCE_FIELDS,
    MixedPrecision,
    merge_made,
    precision_name,
    run_made,
)
from dlam.experiments.runner import WALL_PARTS, WALL_UNKNOWN
from dlam.training.checkpoint import CHECKPOINTS_DIR, CheckpointError, weights_file_sha256

__all__ = [
    "PAGE_MARK",
    "PROVENANCE_FIELDS",
    "StoreMismatch",
    "gather_bench",
    "gather_benchmark",
    "gather_policies",
    "main",
    "render_document",
    "render_pages",
    "stale_pages",
]

_FIGURES = {
    "relations_vs_span.png": "relations_vs_span.png",
    "psnr_vs_span.png": "psnr_vs_span.png",
    "dlam/reconstruction_strip.png": "dlam_reconstruction_strip.png",
    "dlam/latent_pca.png": "dlam_latent_pca.png",
}


def _read_curve(path: Path) -> list[list[float]]:
    if not path.is_file():
        return []
    with path.open() as f:
        return [[float(step), float(value)] for step, value in csv.reader(f)]


def _dataset_digest(path: str) -> str | None:
    """:meth:`~dlam.data.EpisodeDataset.content_digest` of the dataset at ``path`` (``None``
    where there is none: synthetic data, or a dataset gone since); read once per gather for all
    the runs of that dataset (a dataset written again has a new metadata file)."""
    from dlam.data.format import METADATA_FILE

    metadata = Path(path) / METADATA_FILE
    if not metadata.is_file():
        return None
    return _content_digest(os.path.realpath(path), metadata.stat().st_mtime_ns)


@functools.cache
def _content_digest(path: str, _written_ns: int) -> str:
    from dlam.data import load_dataset

    return load_dataset(path).content_digest()


def _weights_sha256(run_dir: Path) -> str | None:
    try:
        return weights_file_sha256(run_dir)
    except CheckpointError:  # a folder without a finished checkpoint (an older store's run)
        return None


def _run_facts(run_dir: Path) -> dict[str, Any]:
    """Steps, batch, CPU threads (``threads``, when the config sets them), wall time (or, when a
    launch ended unseen, ``wall_s_at_least``: the seconds of the launches seen) and the |μ|
    curve of one pretraining folder, the digest of the dataset it read (``data_sha256``, when
    its config names one that is still there: a gather runs in the session that made the runs)
    and that of its final weights (``model_sha256``, the latest checkpoint's)."""
    facts: dict[str, Any] = {}
    config = run_dir / ".hydra" / "config.yaml"
    if config.is_file():
        cfg = OmegaConf.load(config)
        facts["steps"] = int(cfg.trainer.steps)
        facts["batch_size"] = int(cfg.trainer.batch_size)
        if isinstance(threads := OmegaConf.select(cfg, "trainer.num_threads"), int):
            facts["threads"] = threads
        data_path = OmegaConf.select(cfg, "data.path")
        if isinstance(data_path, str) and (digest := _dataset_digest(data_path)) is not None:
            facts["data_sha256"] = digest
    if (digest := _weights_sha256(run_dir)) is not None:
        facts["model_sha256"] = digest
    if (run_dir / "wall_s").is_file():
        facts["wall_s"] = float((run_dir / "wall_s").read_text())
    elif (run_dir / WALL_UNKNOWN).is_file():  # a launch ended unseen: the seen ones bound it
        parts = run_dir / WALL_PARTS
        facts["wall_s_at_least"] = float(parts.read_text()) if parts.is_file() else 0.0
    facts["loc_abs_mean"] = _read_curve(run_dir / "logs" / "scalars" / "train" / "loc_abs_mean.csv")
    return facts


#: Settings that may differ between the sessions whose seeds one store holds: the seed list
#: itself (``seeds``; ``seed`` in the policy experiments), and which runs were linked rather than
#: trained (a link is checked against the run's saved config before it is used).
_SESSION_SETTINGS = ("seeds", "seed", "reuse")


class StoreMismatch(ValueError):
    """Results kept in the store were made otherwise than the results being gathered."""


def _provenance(info: dict[str, Any], evaluation_wall_s: float | None) -> dict[str, Any]:
    made = {key: info.get(key) for key in PROVENANCE_FIELDS}
    return {**made, "evaluation_wall_s": evaluation_wall_s}


def _made_by_runs(directories: Iterable[Path], fallback: dict[str, Any], what: str) -> dict:
    """The provenance of ``what``, made by the runs in ``directories``: each run's own
    ``run_info.json`` (:func:`~dlam.experiments.run_info.run_made`), merged; the runs without
    one (launched before runs recorded their own) count as made by ``fallback``.

    Raises:
        StoreMismatch: the runs ran in different precisions.
    """
    mades = [run_made(directory) for directory in directories]
    known = [made for made in mades if made is not None]
    if len(known) < len(mades):
        known.append({key: fallback.get(key) for key in PROVENANCE_FIELDS})
    try:
        return merge_made(known)
    except MixedPrecision as error:
        raise StoreMismatch(f"{what}: {error}") from None


def _stored_payloads(store: Path) -> dict[str, dict[str, Any]]:
    return {p.stem: json.loads(p.read_text()) for p in sorted(store.glob("seed*.json"))}


def _threads_of_runs(made: dict[str, Any], runs: Iterable[dict[str, Any]]) -> dict[str, Any]:
    """``made`` with the runs' own thread counts where they record others than its ``threads``
    (the session's last invocation): ``"1, 2"`` when an experiment was run in parts."""
    recorded = {r["threads"] for r in runs if "threads" in r}
    if not recorded or recorded == {made.get("threads")}:
        return made
    threads = recorded.pop() if len(recorded) == 1 else threads_cell(sorted(recorded))
    return {**made, "threads": threads}


def _compared_settings(info: dict[str, Any]) -> dict[str, Any]:
    settings = info.get("settings", {})
    return {k: v for k, v in settings.items() if k not in _SESSION_SETTINGS}


def _check_made_alike(
    store: Path, old_info: dict[str, Any], info: dict[str, Any], made: dict[str, dict]
) -> None:
    """Refuse to keep the store's results ``made`` (``{name: provenance}``) next to those
    gathered now (``info``) unless both share the settings (all but the seed list and the
    links) and the precision.

    Raises:
        StoreMismatch: the settings or the precision differ.
    """
    names = ", ".join(made)
    old, new = _compared_settings(old_info), _compared_settings(info)
    if old != new:
        differ = sorted(k for k in old.keys() | new.keys() if old.get(k) != new.get(k))
        raise StoreMismatch(
            f"{store}: {names} were made with other settings ({', '.join(differ)}) than the "
            "results gathered now; rerun them under the current settings or delete their files "
            "from the store"
        )
    precisions = {name: precision_name(m.get("precision")) for name, m in made.items()}
    now = precision_name(info.get("precision"))
    if any(p != now for p in precisions.values()):
        raise StoreMismatch(
            f"{store}: {names} ran in {precisions} but the results gathered now in {now}; "
            "results of one table must share the precision (rerun them, or set precision "
            "explicitly)"
        )


def _kept_seeds(
    store: Path, info: dict[str, Any], gathered: set[str]
) -> tuple[dict[str, dict], dict[str, Any]]:
    """The seeds of ``store`` that this gather does not remake (their run folders may be gone:
    a later session made the other seeds), each with its provenance, and the store's
    run_info (both empty when no seed is kept).

    Raises:
        StoreMismatch: their settings (other than the seed list and the links) or their precision
            differ from those of the seeds gathered now.
    """
    if not (store / "run_info.json").is_file():
        return {}, {}
    old_info = json.loads((store / "run_info.json").read_text())
    old_files = sorted(store.glob("seed*.json"))
    kept = {p.stem: json.loads(p.read_text()) for p in old_files if p.stem not in gathered}
    if not kept:
        return {}, {}
    # a store written before seeds carried their provenance: its run_info made them all
    evaluation = old_info.get("extra_wall_s", {}).get("evaluation")
    legacy = _provenance(old_info, evaluation if len(old_files) == 1 else None)
    for payload in kept.values():
        payload.setdefault("made", legacy)
    _check_made_alike(store, old_info, info, {n: p["made"] for n, p in kept.items()})
    return kept, old_info


def _check_same_pretraining_data(
    store: Path, kept: dict[str, dict[str, Any]], gathered: dict[str, dict[str, Any]]
) -> None:
    """Refuse kept seeds whose run read a dataset of another digest than the same run of the
    seeds gathered now. A digest not recorded (synthetic data, a store older than the digests)
    is not compared: the pretraining stores hold seeds from before it was recorded.

    Raises:
        StoreMismatch: a run's dataset digests differ between the kept and the gathered seeds.
    """
    now: dict[str, str] = {}
    for payload in gathered.values():
        for run, facts in payload["runs"].items():
            if facts.get("data_sha256"):
                now.setdefault(run, facts["data_sha256"])
    for seed, payload in kept.items():
        for run, facts in payload.get("runs", {}).items():
            old = facts.get("data_sha256")
            if old and run in now and old != now[run]:
                raise StoreMismatch(
                    f"{store}: {seed}/{run} read data of digest {old}, the same run gathered now "
                    f"{now[run]}; seeds of one table must read the same data: collect it again "
                    "with the same settings, or delete the kept seed's file from the store"
                )


def _seed_order(payloads: dict[str, Any]) -> list[str]:
    return sorted(payloads, key=lambda name: int(name[4:]))


def _store_info(info: dict[str, Any], order: list[str]) -> dict[str, Any]:
    """The latest gather's run_info with the seed list of the whole store (its ``seed`` setting
    where it names the seeds so, as the policy experiments do)."""
    settings = info.get("settings", {})
    key = "seed" if "seed" in settings and "seeds" not in settings else "seeds"
    return {**info, "settings": {**settings, key: " ".join(name[4:] for name in order)}}


def _write_store(store: Path, info: dict[str, Any], payloads: dict[str, Any]) -> None:
    """Rewrite the store's run_info and seeds; its printouts (``*.txt``) stay until a gather
    of printouts replaces them (their run folder may be gone)."""
    printouts = {p.name: p.read_bytes() for p in store.glob("*.txt")}
    if store.exists():
        shutil.rmtree(store)
    store.mkdir(parents=True)
    for name, data in printouts.items():
        (store / name).write_bytes(data)
    (store / "run_info.json").write_text(json.dumps(info, indent=2) + "\n")
    for name in _seed_order(payloads):
        (store / f"{name}.json").write_text(json.dumps(payloads[name], indent=1) + "\n")


def _made_if_unchanged(
    made: dict[str, Any] | None,
    old_result: Any,
    result: Any,
    old_runs: dict[str, dict[str, Any]],
    runs: dict[str, dict[str, Any]],
) -> dict[str, Any] | None:
    """``made``, the provenance the store records for a result gathered again, when it is the
    same result (equal once written as JSON: ``NaN`` equals ``NaN``) of the same weights (every
    run's ``model_sha256`` recorded and equal); else ``None``. Such a result's runs may predate
    their own ``run_info.json``, and the experiment's is that of the latest invocation."""
    if not made or json.dumps(old_result, sort_keys=True) != json.dumps(result, sort_keys=True):
        return None
    for name, facts in runs.items():
        digest = facts.get("model_sha256")
        if digest is None or old_runs.get(name, {}).get("model_sha256") != digest:
            return None
    return made


def gather_benchmark(source: Path, store: Path) -> int:
    """Copy one experiment folder's results into the store; returns the number of seeds found.

    Seeds that the store holds and ``source`` does not are kept (a session remakes only some
    seeds; the run folders of the others may be gone), after a check that they were made with
    the same settings and precision and that each of their runs read the dataset of the same
    digest as that run now, where both were recorded (:class:`StoreMismatch` otherwise). Each
    run's facts carry that digest (``data_sha256``). Each ``seed<s>.json``
    carries its provenance (``made``: commit, hardware, precision, start, evaluation time), read
    from the ``run_info.json`` of its runs and comparison (:func:`_made_by_runs`; for runs older
    than those, the store's record of the same seed, else the experiment's ``run_info.json``);
    the store's ``run_info.json`` is that of the latest gather with the seed list of the whole
    store. The figures are those of the lowest seed.
    """
    info = json.loads((source / "run_info.json").read_text())
    seeds = sorted(source.glob("seed*/compare/comparison.json"), key=lambda p: p.parts[-3])
    if not seeds:
        return 0
    stored = _stored_payloads(store)
    payloads: dict[str, dict[str, Any]] = {}
    for comparison in seeds:
        seed_dir = comparison.parent.parent
        metrics = json.loads(comparison.read_text())
        overrides = OmegaConf.load(comparison.parent / ".hydra" / "config.yaml")
        directories = [Path(str(c)) for c in overrides.checkpoints]
        runs = {
            name: _run_facts(directory)
            for name, directory in zip(overrides.names, directories, strict=True)
        }
        wall = comparison.parent / "wall_s"
        evaluation = float(wall.read_text()) if wall.is_file() else None
        old = stored.get(seed_dir.name, {})
        made = _made_by_runs(
            [*directories, comparison.parent],
            _made_if_unchanged(
                old.get("made"), old.get("metrics"), metrics, old.get("runs", {}), runs
            )
            or info,
            seed_dir.name,
        )
        payloads[seed_dir.name] = {
            "metrics": metrics,
            "runs": runs,
            "made": {**_threads_of_runs(made, runs.values()), "evaluation_wall_s": evaluation},
        }
    kept, old_info = _kept_seeds(store, info, set(payloads))
    _check_same_pretraining_data(store, kept, payloads)
    old_figures = {p.name: p.read_bytes() for p in store.glob("*.png")} if kept else {}
    every = {**kept, **payloads}
    order = _seed_order(every)
    extra = dict(old_info.get("extra_wall_s", {}))
    extra.pop("evaluation", None)
    extra.update({p.parent.name: float(p.read_text()) for p in source.glob("*/wall_s")})
    evaluations = [every[name]["made"].get("evaluation_wall_s") for name in order]
    if any(e is not None for e in evaluations):
        extra["evaluation"] = sum(e for e in evaluations if e is not None)
    info = _store_info(info, order)
    if extra:
        info["extra_wall_s"] = extra
    _write_store(store, info, every)
    if order[0] in kept:
        for figure, data in old_figures.items():
            (store / figure).write_bytes(data)
    else:
        first = seeds[0].parent
        for src, dst in _FIGURES.items():
            if (first / src).is_file():
                shutil.copyfile(first / src, store / dst)
    return len(seeds)


def gather_policies(source: Path, store: Path) -> int:
    """Copy the policy evaluations (``seed<s>/<policy>/eval/results.json``) into the store,
    with the training facts of the run whose checkpoint each evaluation names (which may live
    under another folder: a re-evaluation of trained policies) and their provenance
    (``runs[<policy>]["made"]``, from the ``run_info.json`` of its training and evaluation
    folders, as :func:`gather_benchmark` reads a seed's); returns the number of seeds found.

    The policies of the store that ``source`` lacks are kept, seed by seed and policy by policy
    (a session trains and evaluates some of them; the run folders of the others may be gone),
    once checked to be comparable with those gathered now: the same settings and precision
    (:func:`gather_benchmark`'s check), the same training data (the digest every policy
    checkpoint records, :meth:`~dlam.data.EpisodeDataset.content_digest`) and, for a latent
    policy whose encoder has the same path as one gathered now, the same encoder weights (a
    retrained encoder must be the same model). Policies are listed in the order of the
    experiment's ``policies`` setting.

    Raises:
        StoreMismatch: a kept policy fails one of these checks (the store is left untouched).
    """
    results = sorted(source.glob("seed*/*/eval/results.json"))
    if not results:
        return 0
    info = json.loads((source / "run_info.json").read_text())
    stored = _stored_payloads(store)
    by_seed: dict[str, dict[str, Any]] = {}
    for path in results:
        run_dir = path.parent.parent
        seed = by_seed.setdefault(run_dir.parent.name, {"results": {}, "runs": {}})
        result = seed["results"][run_dir.name] = json.loads(path.read_text())
        checkpoint = Path(result["checkpoint"])
        trained = checkpoint.parents[1] if checkpoint.parent.name == CHECKPOINTS_DIR else checkpoint
        facts = _run_facts(trained)
        facts.pop("loc_abs_mean")
        if (path.parent / "wall_s").is_file():
            facts["eval_wall_s"] = float((path.parent / "wall_s").read_text())
        name = f"{run_dir.parent.name}/{run_dir.name}"
        old = stored.get(run_dir.parent.name, {})
        old_facts = old.get("runs", {}).get(run_dir.name, {})
        recorded = _made_if_unchanged(
            old_facts.get("made") or old.get("made"),
            old.get("results", {}).get(run_dir.name),
            result,
            {run_dir.name: old_facts},
            {run_dir.name: facts},
        )
        made = _made_by_runs([trained, path.parent], recorded or info, name)
        seed["runs"][run_dir.name] = {**facts, "made": _threads_of_runs(made, [facts])}
    kept = _kept_policies(store, info, by_seed)
    order = str(info.get("settings", {}).get("policies", "")).split()
    every: dict[str, dict[str, Any]] = {}
    for name in kept.keys() | by_seed.keys():
        merged = {
            part: {**kept.get(name, {}).get(part, {}), **by_seed.get(name, {}).get(part, {})}
            for part in ("results", "runs")
        }
        present = merged["results"]
        listed = [p for p in order if p in present] + sorted(p for p in present if p not in order)
        every[name] = {part: {p: merged[part][p] for p in listed} for part in ("results", "runs")}
    _write_store(store, _store_info(info, _seed_order(every)), every)
    return len(by_seed)


def _kept_policies(
    store: Path, info: dict[str, Any], gathered: dict[str, dict[str, Any]]
) -> dict[str, dict[str, Any]]:
    """``{seed<s>: {"results": {policy: ...}, "runs": {policy: facts}}}``: the store's policies
    that ``gathered`` does not hold, each with its provenance in ``runs[policy]["made"]``
    (from its seed's, or from the store's run_info in a store older than both), once checked
    (see :func:`gather_policies`)."""
    if not (store / "run_info.json").is_file():
        return {}
    old_info = json.loads((store / "run_info.json").read_text())
    kept: dict[str, dict[str, Any]] = {}
    for path in sorted(store.glob("seed*.json")):
        payload = json.loads(path.read_text())
        remade = gathered.get(path.stem, {}).get("results", {})
        seed_made = payload.get("made") or _provenance(old_info, None)
        for policy, result in payload["results"].items():
            if policy in remade:
                continue
            facts = {**payload.get("runs", {}).get(policy, {})}
            facts.setdefault("made", seed_made)
            entry = kept.setdefault(path.stem, {"results": {}, "runs": {}})
            entry["results"][policy], entry["runs"][policy] = result, facts
    made = {f"{s}/{p}": e["runs"][p]["made"] for s, e in kept.items() for p in e["runs"]}
    if made:
        _check_made_alike(store, old_info, info, made)
        _check_same_inputs(store, kept, gathered)
    return kept


def _entries(seeds: dict[str, dict[str, Any]]) -> list[tuple[str, str, dict[str, Any]]]:
    """``(seed<s>, policy, results.json)`` of every policy of ``seeds``."""
    return [(s, p, r) for s, payload in seeds.items() for p, r in payload["results"].items()]


def _check_same_inputs(
    store: Path, kept: dict[str, dict[str, Any]], gathered: dict[str, dict[str, Any]]
) -> None:
    """Refuse kept policies trained on other data, or on another encoder of the same path,
    than the policies gathered now (a digest not recorded cannot be checked: refused too)."""

    def data(result: dict[str, Any]) -> str | None:
        return (result.get("data") or {}).get("sha256")

    old, new = _entries(kept), _entries(gathered)
    digests = {data(r) for *_, r in old + new}
    if None in digests or len(digests) > 1:
        names = ", ".join(f"{s}/{p}" for s, p, _ in old)
        raise StoreMismatch(
            f"{store}: {names} were trained on data {sorted({str(data(r)) for *_, r in old})}, "
            f"the policies gathered now on {sorted({str(data(r)) for *_, r in new})} (dataset "
            "digests; None: not recorded); policies of one table must read the same data: "
            "collect it again with the same settings, or delete their files from the store"
        )
    now: dict[tuple[str, str], set[str | None]] = {}
    for _, policy, result in new:
        if encoder := result.get("encoder"):
            now.setdefault((policy, str(encoder.get("path"))), set()).add(encoder.get("sha256"))
    for seed, policy, result in old:
        encoder = result.get("encoder") or {}
        key = (policy, str(encoder.get("path")))
        if not encoder or key not in now:
            continue
        weights = now[key] | {encoder.get("sha256")}
        if None in weights or len(weights) > 1:
            raise StoreMismatch(
                f"{store}: {seed}/{policy}'s encoder {key[1]} had weights "
                f"{encoder.get('sha256')}, the same encoder gathered now has "
                f"{sorted(str(w) for w in now[key])} (None: not recorded); a retrained encoder "
                "must be the same model: pretrain it with the same settings and precision, or "
                "rerun the kept policies"
            )


def _encoder_notes(
    collapsed: dict[str, dict[int, bool]], seeds: dict[int, dict[str, Any]]
) -> dict[str, str]:
    """``{policy: note}``: in how many of a latent policy's seeds the encoder benchmark flagged
    its encoder's latent collapsed (policy seed ``s`` is labelled by encoder seed ``s``; seeds
    of the benchmark without that policy do not count)."""
    notes = {}
    for variant, by_seed in collapsed.items():
        policy_seeds = [s for s, payload in seeds.items() if variant in payload["results"]]
        if not policy_seeds:
            continue
        flags = [by_seed[s] for s in policy_seeds if s in by_seed]
        note = f"collapsed in {sum(flags)}/{len(flags)} seeds"
        missing = len(policy_seeds) - len(flags)
        notes[variant] = note + (f" ({missing} not in the encoder benchmark)" if missing else "")
    return notes


def _policy_section(
    folder: Path, encoders: dict[str, dict[int, bool]], title: str, description: str
) -> str:
    info, seeds = load_policy_store(folder)
    settings = "\n".join(f"- {k}: `{v}`" for k, v in info.get("settings", {}).items())

    def made(m: dict[str, Any]) -> str:
        return f"{m.get('hardware')}; commit `{m.get('commit')}`; started {m.get('started')}"

    made_by: dict[str, dict[str, Any]] = {}
    for seed, payload in seeds.items():
        # one line per seed, or per policy where a seed's policies come from several sessions
        runs = {p: payload.get("runs", {}).get(p, {}) for p in payload["results"]}
        made_of = {p: facts.get("made") or payload.get("made", {}) for p, facts in runs.items()}
        if len({made(m) for m in made_of.values()}) <= 1:
            made_by[str(seed)] = next(iter(made_of.values()), {})
        else:
            made_by.update({f"{seed}, {p}": m for p, m in made_of.items()})
    provenance = "\n".join(provenance_lines(info, made_by, made))
    return "\n\n".join(
        [
            f"## {title}",
            description,
            f"{provenance}\n{settings}",
            policy_tables(seeds, collapsed=_encoder_notes(encoders, seeds)),
        ]
    )


def gather_bench(source: Path, store: Path) -> int:
    """Copy the benchmark printouts (``<cpu kind>/<name>.txt``, first line the command) into the
    store; returns how many."""
    files = sorted(source.glob("*/*.txt"))
    for path in files:
        target = store / path.parent.name / path.name
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(path, target)
    return len(files)


def _printouts(folder: Path) -> list[str]:
    """Each ``<name>.txt`` of ``folder`` (first line the command) as a command + output block."""
    blocks = []
    for path in sorted(folder.glob("*.txt")):
        command, _, output = path.read_text().partition("\n")
        blocks.append(f"`{command}`\n\n```text\n{output.strip()}\n```")
    return blocks


def _printouts_part(folder: Path) -> str:
    """An experiment section's ``### Printouts`` (empty when ``folder`` holds none)."""
    printouts = _printouts(folder)
    return "\n\n" + "\n\n".join(["### Printouts", *printouts]) if printouts else ""


def _bench_section(folder: Path, experiment: Experiment) -> str:
    """The printouts of ``folder`` (``<cpu kind>/<name>.txt``), one subsection per kind of CPU,
    named by the experiment's ``cpu_kinds``."""
    kinds = sorted(path for path in folder.iterdir() if path.is_dir() and any(path.glob("*.txt")))
    blocks = []
    for kind in kinds:
        named = experiment.cpu_kinds.get(kind.name, {"heading": kind.name, "note": ""})
        note = named["note"]
        blocks.extend([f"### {named['heading']}", *([note] if note else []), *_printouts(kind)])
    return "\n\n".join([f"## {experiment.title}", experiment.description, *blocks])


def gather_printouts(source: Path, store: Path) -> int:
    """Copy the printouts (``<name>.txt``, first line the command) into the store; returns
    how many."""
    files = sorted(source.glob("*.txt"))
    for path in files:
        store.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(path, store / path.name)
    return len(files)


#: The first line of every generated page: what marks a page of the store as generated (a page
#: so marked that the render no longer produces is stale and is deleted).
PAGE_MARK = (
    "<!-- Generated by `python -m dlam.recipes.results` from the metrics files: do not edit. -->"
)


def _link(target: Path, origin: Path) -> str:
    """The relative link from a file in folder ``origin`` to ``target``."""
    return Path(os.path.relpath(target, origin)).as_posix()


def _sections(store: Path, experiments: tuple[Experiment, ...]) -> dict[str, str]:
    """Every experiment's section that the store has results for, in document order (figure
    links relative to the store, where the pages are)."""
    sections: dict[str, str] = {}
    encoders: dict[str, dict[str, dict[int, bool]]] = {}  # {benchmark: {variant: {seed: ...}}}
    benches: dict[str, Benchmark] = {}
    preset_notes = _preset_notes()
    for experiment in experiments:
        folder = store / experiment.name
        if experiment.kind == "bench":
            if any(folder.glob("*/*.txt")):
                sections[experiment.name] = _bench_section(folder, experiment)
            continue
        if experiment.kind == "printouts":
            if any(folder.glob("*.txt")):
                title = f"## {experiment.title}"
                blocks = [title, experiment.description, *_printouts(folder)]
                sections[experiment.name] = "\n\n".join(blocks)
            continue
        if not (folder / "run_info.json").is_file():
            continue
        if experiment.kind == "policy":
            collapsed = encoders.get(str(experiment.encoder_benchmark), {})
            sections[experiment.name] = _policy_section(
                folder, collapsed, experiment.title, experiment.description
            ) + _printouts_part(folder)
            continue
        bench = benches[experiment.name] = load_benchmark(folder, figures_relative_to=store)
        validation = None
        if experiment.validation is not None:
            if experiment.validation not in benches:
                raise FileNotFoundError(
                    f"{experiment.name} is evaluated beside the validation windows of "
                    f"{experiment.validation}, whose results are not in {store}: gather them "
                    "first"
                )
            validation = benches[experiment.validation]
        sections[experiment.name] = render_benchmark(
            bench,
            title=experiment.title,
            description=experiment.description + preset_notes.get(experiment.name, ""),
            comparison=experiment.comparison,
            validation=validation,
        )
        sections[experiment.name] += _printouts_part(folder)
        encoders[experiment.name] = {
            v: {s.seed: bool(s.metrics[v]["informativeness"]["collapsed"]) for s in bench.seeds}
            for v in bench.variants
        }
    return sections


def _preset_notes() -> dict[str, str]:
    """``{experiment: paragraph}``: for each experiment whose settings a preset holds, the
    paragraph that names the preset (appended to the experiment's description)."""
    notes: dict[str, str] = {}
    for preset in (load_preset(n) for n in preset_names()):
        if preset.experiment:
            notes[preset.experiment] = notes.get(preset.experiment, "") + (
                f"\n\nThe preset `{preset.name}` holds these settings (`preset={preset.name}`; "
                f"departures from the paper: {departures_markdown(preset.departures)})."
            )
    return notes


def render_pages(
    store: Path,
    doc: Path,
    experiments: tuple[Experiment, ...] | None = None,
    document: Document | None = None,
    pages: tuple[Page, ...] | None = None,
) -> dict[Path, str]:
    """Every generated file from the store: the document ``doc`` first, then its pages
    (``<store>/<page>.md``, in the order of its contents), then ``<store>/headline.json``.

    The document holds the title, the introduction, the headline (rendered from the headline's
    JSON text read back, so from its data alone), the contents (a link per page) and the notes
    (``<store>/notes.md``, verbatim). Each experiment with results has its section on its page:
    its own, or the shared page of ``pages`` that lists it.

    Args:
        store (Path): the results store (``docs/results``).
        doc (Path): where the document will be written.
        experiments (tuple of Experiment, optional): defaults to :func:`load_experiments`.
        document (Document, optional): the title and introduction; defaults to
            :func:`load_document`.
        pages (tuple of Page, optional): the shared pages; defaults to :func:`load_pages`.
    """
    if experiments is None:
        experiments = load_experiments()
    if document is None:
        document = load_document()
    if pages is None:
        pages = load_pages()
    sections = _sections(store, experiments)
    by_page: dict[str, list[str]] = {}
    for name in sections:
        by_page.setdefault(page_of(name, pages), []).append(name)
    shared = {p.name: p for p in pages}
    order = [n for n in by_page if n not in shared] + [p.name for p in pages if p.name in by_page]
    titles = {e.name: e.title for e in experiments}
    back = f"[← {document.title}]({_link(doc, store)})"
    out: dict[Path, str] = {}
    contents = []
    for name in order:
        target = _link(store / f"{name}.md", doc.parent)
        if name in shared:
            page = shared[name]
            head = [f"# {page.title}", page.intro]
            listed = "".join(f"\n  - {titles[e]}" for e in by_page[name])
            contents.append(f"- [{page.title}]({target}){listed}")
        else:
            head = []
            contents.append(f"- [{titles[name]}]({target})")
        body = [PAGE_MARK + "\n" + back, *head, *(sections[e] for e in by_page[name])]
        out[store / f"{name}.md"] = "\n\n".join(body) + "\n"
    headline_text = headline_json(build_headline(store, experiments, pages))
    headline = render_headline(
        json.loads(headline_text), link=lambda page: _link(store / page, doc.parent)
    )
    notes = store / "notes.md"
    parts = [f"# {document.title}", document.intro.replace("{store}", store.as_posix())]
    if headline:
        parts.append(headline)
    if contents:
        parts.append("## Contents\n\n" + "\n".join(contents))
    if notes.is_file():
        parts.append(notes.read_text().strip())
    return {
        doc: "\n\n".join(parts) + "\n",
        **out,
        store / HEADLINE_FILE: headline_text,
    }


def render_document(
    store: Path,
    doc: Path,
    experiments: tuple[Experiment, ...] | None = None,
    document: Document | None = None,
) -> str:
    """The document's own text (:func:`render_pages` has it and its pages)."""
    return render_pages(store, doc, experiments, document)[doc]


def stale_pages(store: Path, produced: Iterable[Path]) -> list[Path]:
    """The generated pages of ``store`` (first line :data:`PAGE_MARK`) not in ``produced``."""
    keep = {Path(p) for p in produced}
    return [
        path
        for path in sorted(store.glob("*.md"))
        if path not in keep and path.read_text().startswith(PAGE_MARK)
    ]


def main(argv: list[str] | None = None) -> None:
    """The ``dlam-results`` entry point."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=Path, default=Path("runs/results"))
    parser.add_argument("--store", type=Path, default=Path("docs/results"))
    parser.add_argument("--out", type=Path, default=Path("docs/RESULTS.md"))
    parser.add_argument("--no-gather", action="store_true", help="render from the store only")
    args = parser.parse_args(argv)
    if not args.no_gather:
        for experiment in load_experiments():
            name = experiment.name
            if experiment.kind == "bench":
                found = gather_bench(args.runs / name, args.store / name)
                print(f"[dlam-results] {name}: {found} printout(s)")
            elif experiment.kind == "printouts":
                found = gather_printouts(args.runs / name, args.store / name)
                print(f"[dlam-results] {name}: {found} printout(s)")
            elif experiment.kind == "policy":
                source = args.runs / str(experiment.source)
                if (source / "run_info.json").is_file():
                    found = gather_policies(source, args.store / name)
                    printouts = gather_printouts(source, args.store / name)
                    print(
                        f"[dlam-results] {name}: {found} seed(s) of policies and {printouts} "
                        f"printout(s) from {experiment.source}"
                    )
            elif (args.runs / name / "run_info.json").is_file():
                found = gather_benchmark(args.runs / name, args.store / name)
                printouts = gather_printouts(args.runs / name, args.store / name)
                print(
                    f"[dlam-results] {name}: {found} seed(s) and {printouts} printout(s) from "
                    f"{args.runs / name}"
                )
    args.out.parent.mkdir(parents=True, exist_ok=True)
    files = render_pages(args.store, args.out)
    for path, text in files.items():
        path.write_text(text)
        print(f"[dlam-results] wrote {path}")
    for path in stale_pages(args.store, files):
        path.unlink()
        print(f"[dlam-results] removed {path} (no longer produced)")


if __name__ == "__main__":
    main()
