"""The run definition of an experiment, the ``run:`` block of its config file.

A run definition names every recipe command of an experiment as data. :func:`dlam.experiments.plan`
turns it into steps, :func:`dlam.experiments.execute` runs them. Every list of overrides is passed
to its recipe word for word, in the file's order. Paths are relative to the folder the runner is
started in (the checkout's root).

The steps, in the order they run:

1. ``run_info``: ``<output>/run_info.json`` (commit, hardware, threads, precision and the
   ``run_info`` settings), copied to ``<policy_output>`` when that is another folder; each
   command below, when it launches, also writes its own ``run_info.json`` into its folder (the
   provenance of that run, which the results' gather reads: the experiment's file is that of
   the latest invocation);
2. ``collect``: ``python -m dlam.recipes.collect <collect> progress=false`` into
   ``<output>/collect`` (its ``done`` and ``wall_s``);
3. per seed of ``seeds``, per run of ``variants`` (a run per variant, named by it) or ``runs``:
   ``python -m dlam.recipes.pretrain model=<variant> <pretrain> trainer.seed=<seed>
   trainer.num_threads=<threads> trainer.checkpoint_every=250 trainer.log_every=50
   trainer.progress=false <run_overrides> <the run's overrides>
   output_dir=<output>/seed<seed>/<run> resume=true``, or,
   when ``links`` holds ``seed<seed>/<run>``, a link to that finished run once its saved config is
   checked to equal that command's (:mod:`dlam.experiments.reuse`); then, with ``compare``,
   ``python -m dlam.recipes.compare checkpoints=[...] names=[...] <compare> <compare_options>
   output_dir=<output>/seed<seed>/compare``;
4. per seed, per policy of ``policies``: ``label`` (an encoder's latent means, once per encoder:
   into ``<trained_root>/labels/<policy>`` for the encoders of seed 0, else
   ``<trained_root>/labels/seed<e>/<policy>``), ``train_policy`` and ``evaluate_policy``, or, when
   ``policy_links`` holds ``seed<seed>/<policy>``, a link to that finished policy run once its
   saved training config is checked to equal that command's (and, where the evaluation lies in
   the policy's folder, its saved evaluation config too, the checkpoint compared through links);
5. ``bench``: one ``python -m dlam.bench`` printout per entry; ``printouts``: one printout of
   any module per entry.

=====================  =====================================================================
key                    meaning
=====================  =====================================================================
``output``             the experiment's folder (``runs/results/<name>`` by convention)
``env``                environment variables every command gets unless already set
                       (``OMP_NUM_THREADS=<threads>``, ``dlam-experiment --threads``, default
                       1, and ``PYTHONUNBUFFERED=1`` are always set)
``run_info``           the settings of ``run_info.json`` (``{name: value}``); ``{word}`` in a
                       value is replaced by one of :data:`RUN_INFO_WORDS`; absent: no file
``collect``            overrides of the collection recipe; absent: no collection
``pretrain``           pretraining overrides common to every run (before the seed)
``variants``           the runs, one per variant, named by it (exclusive with ``runs``)
``runs``               named runs, in comparison order: ``{name: {variant, overrides}}``, or
                       ``{name: {path}}``, a finished run used in place (compared, not trained)
``run_overrides``      overrides every trained run appends after the runner's own
``seeds``              the training seeds (default ``[0]``)
``links``              ``{"seed<s>/<run>": folder}``: runs taken from an identical finished run
``compare``            the comparison's window and measurement overrides; absent: no comparison
``compare_options``    the comparison's output options, after ``compare``; ``{first_seed}`` in
                       one is ``true`` for the first seed and ``false`` for the others
``policies``           ``action_only`` or the runs whose frozen encoders label a joint policy
``pretrained``         the folder of those encoders' runs (default ``output``)
``encoder_seed``       the seed of the encoders that label every policy seed (one labelling per
                       policy); absent: each policy seed's own encoder seed
``policy_links``       ``{"seed<s>/<policy>": folder}``: policies taken from an identical
                       finished policy run (its folder, the training's ``output_dir``)
``policy_data``        the dataset the encoders label (needed with a joint policy)
``policy_output``      the folder of the policy evaluations (default ``output``)
``trained_root``       the folder of the trained policies (default ``policy_output``); one whose
                       policies are done re-evaluates them under other ``policy_evaluate``
``policy_label``       overrides of ``dlam.recipes.label`` (e.g. ``gap=10``), every labelling
``policy_train``       overrides of ``dlam.recipes.train_policy``
``policy_evaluate``    overrides of ``dlam.recipes.evaluate_policy``
``workers``            ``num_workers`` of the policy evaluations (default 2)
``bench``              ``{printout name: dlam.bench arguments}``, written to
                       ``<output>/<cpu kind>/<name>.txt`` (first line the command)
``printouts``          ``{printout name: "<module> <arguments>"}``, ``python -m`` of any module
                       (the expert-success commands), written to ``<output>/<name>.txt``
=====================  =====================================================================
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from typing import Any

__all__ = ["RUN_INFO_WORDS", "RunDefinition", "RunSpec"]

#: The ``{word}`` placeholders of ``run_info`` values: each is the run definition's entry of that
#: name joined by spaces (``links`` as ``key=folder`` pairs, ``runs`` as ``name variant
#: overrides;`` groups).
RUN_INFO_WORDS = (
    "seeds",
    "variants",
    "runs",
    "policies",
    "collect",
    "pretrain",
    "compare",
    "policy_label",
    "policy_train",
    "policy_evaluate",
    "links",
    "encoder_seed",
    "policy_links",
)

_PLACEHOLDER = re.compile(r"\{(\w+)\}")


def _strings(value: Any, key: str, origin: str) -> tuple[str, ...]:
    """A list of strings (overrides, names) as a tuple, or a refusal naming ``key``."""
    if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
        raise ValueError(f"{origin}: run.{key} must be a list of strings, got {value!r}")
    return tuple(value)


def _mapping(value: Any, key: str, origin: str) -> dict[str, str]:
    """A ``{str: scalar}`` mapping with string values, or a refusal naming ``key``."""
    if not isinstance(value, Mapping) or not all(isinstance(k, str) for k in value):
        raise ValueError(f"{origin}: run.{key} must map names to values, got {value!r}")
    if not all(isinstance(v, str | int | float) for v in value.values()):
        raise ValueError(f"{origin}: run.{key} must map names to strings, got {value!r}")
    return {k: str(v) for k, v in value.items()}


@dataclass(frozen=True)
class RunDefinition:
    """One named run of ``runs``.

    Attributes:
        variant (str, optional): the pretrained variant (``model=<variant>``); ``None`` for a
            finished run used in place.
        overrides (tuple of str): the run's own pretraining overrides, after ``run_overrides``.
        path (str, optional): a finished run's folder, compared as it is (never trained).
    """

    variant: str | None = None
    overrides: tuple[str, ...] = ()
    path: str | None = None

    @classmethod
    def from_dict(cls, name: str, values: Any, *, origin: str) -> RunDefinition:
        """Build from ``{variant, overrides}`` or ``{path}``, refusing anything else."""
        if not isinstance(values, Mapping) or set(values) - {"variant", "overrides", "path"}:
            raise ValueError(
                f"{origin}: run.runs.{name} must be {{variant, overrides}} or {{path}}, got "
                f"{values!r}"
            )
        if ("path" in values) == ("variant" in values) or (
            "path" in values and "overrides" in values
        ):
            raise ValueError(
                f"{origin}: run.runs.{name} needs either a variant (and overrides) or a path"
            )
        for key in ("variant", "path"):
            if key in values and not isinstance(values[key], str):
                raise ValueError(f"{origin}: run.runs.{name}.{key} must be a string")
        return cls(
            variant=values.get("variant"),
            overrides=_strings(values.get("overrides", []), f"runs.{name}.overrides", origin),
            path=values.get("path"),
        )


@dataclass(frozen=True)
class RunSpec:
    """An experiment's run definition (see the module docstring for what each field means)."""

    output: str
    env: Mapping[str, str] = field(default_factory=dict)
    run_info: Mapping[str, str] | None = None
    collect: tuple[str, ...] | None = None
    pretrain: tuple[str, ...] = ()
    runs: Mapping[str, RunDefinition] = field(default_factory=dict)
    run_overrides: tuple[str, ...] = ()
    seeds: tuple[int, ...] = (0,)
    links: Mapping[str, str] = field(default_factory=dict)
    compare: tuple[str, ...] | None = None
    compare_options: tuple[str, ...] = ()
    policies: tuple[str, ...] = ()
    pretrained: str | None = None
    encoder_seed: int | None = None
    policy_links: Mapping[str, str] = field(default_factory=dict)
    policy_data: str | None = None
    policy_output: str | None = None
    trained_root: str | None = None
    policy_label: tuple[str, ...] = ()
    policy_train: tuple[str, ...] = ()
    policy_evaluate: tuple[str, ...] = ()
    workers: int = 2
    bench: Mapping[str, str] = field(default_factory=dict)
    printouts: Mapping[str, str] = field(default_factory=dict)

    @property
    def variants(self) -> tuple[str, ...]:
        """The names of the runs, in comparison order."""
        return tuple(self.runs)

    @classmethod
    def from_dict(cls, values: Any, *, origin: str) -> RunSpec:
        """Build from the ``run:`` mapping of an experiment file.

        ``variants: [a, b]`` is read as ``runs: {a: {variant: a}, b: {variant: b}}``.

        Args:
            values (mapping): the ``run:`` block.

        Keyword Args:
            origin (str): the file, named in every error.

        Raises:
            ValueError: an unknown or mistyped key, both ``variants`` and ``runs``, a link or
                policy naming no run, a policy link naming no policy, a joint policy without
                ``policy_data``, or an unknown
                ``{word}`` of ``run_info``; the message names ``origin`` and the key.
        """
        if not isinstance(values, Mapping):
            raise ValueError(f"{origin}: run must be a mapping, got {values!r}")
        allowed = [f.name for f in fields(cls)] + ["variants"]
        unknown = [key for key in values if key not in allowed]
        if unknown:
            raise ValueError(f"{origin}: unknown run key(s) {unknown}; valid keys: {allowed}")
        if not isinstance(values.get("output"), str):
            raise ValueError(f"{origin}: run.output must be a folder, got {values.get('output')!r}")
        if "variants" in values and "runs" in values:
            raise ValueError(f"{origin}: run has both variants and runs; give one")
        kwargs: dict[str, Any] = {"output": values["output"]}
        for key in ("collect", "compare"):
            if values.get(key) is not None:
                kwargs[key] = _strings(values[key], key, origin)
        for key in (
            "pretrain",
            "run_overrides",
            "compare_options",
            "policies",
            "policy_label",
            "policy_train",
            "policy_evaluate",
        ):
            if key in values:
                kwargs[key] = _strings(values[key], key, origin)
        for key in ("env", "links", "policy_links", "bench", "printouts"):
            if key in values:
                kwargs[key] = _mapping(values[key], key, origin)
        if values.get("run_info") is not None:
            kwargs["run_info"] = _mapping(values["run_info"], "run_info", origin)
            for text in kwargs["run_info"].values():
                bad = [w for w in _PLACEHOLDER.findall(text) if w not in RUN_INFO_WORDS]
                if bad:
                    raise ValueError(
                        f"{origin}: run.run_info names {bad}; valid words: {list(RUN_INFO_WORDS)}"
                    )
        for key in ("pretrained", "policy_data", "policy_output", "trained_root"):
            if key in values:
                if not isinstance(values[key], str):
                    raise ValueError(f"{origin}: run.{key} must be a folder, got {values[key]!r}")
                kwargs[key] = values[key]
        for key in ("workers", "encoder_seed"):
            if values.get(key) is not None:
                if not isinstance(values[key], int) or isinstance(values[key], bool):
                    raise ValueError(f"{origin}: run.{key} must be an int, got {values[key]!r}")
                kwargs[key] = values[key]
        if "seeds" in values:
            seeds = values["seeds"]
            if not isinstance(seeds, list) or not all(
                isinstance(s, int) and not isinstance(s, bool) for s in seeds
            ):
                raise ValueError(f"{origin}: run.seeds must be a list of ints, got {seeds!r}")
            kwargs["seeds"] = tuple(seeds)
        if "variants" in values:
            names = _strings(values["variants"], "variants", origin)
            kwargs["runs"] = {name: RunDefinition(variant=name) for name in names}
        elif "runs" in values:
            if not isinstance(values["runs"], Mapping):
                raise ValueError(f"{origin}: run.runs must map names to runs")
            kwargs["runs"] = {
                str(name): RunDefinition.from_dict(str(name), run, origin=origin)
                for name, run in values["runs"].items()
            }
        spec = cls(**kwargs)
        spec._check(origin)
        return spec

    def _check(self, origin: str) -> None:
        """Cross-field checks: links name trained runs of a seed, joint policies have data."""
        trained = {n for n, r in self.runs.items() if r.path is None}
        stray = sorted(
            key
            for key in self.links
            if not re.fullmatch(r"seed\d+/.+", key) or key.partition("/")[2] not in trained
        )
        if stray:
            raise ValueError(
                f"{origin}: run.links names {stray}; a key is seed<s>/<run> of a trained run "
                f"({sorted(trained)})"
            )
        if any(p != "action_only" for p in self.policies) and self.policy_data is None:
            raise ValueError(f"{origin}: run.policies has a joint policy but no policy_data")
        stray = sorted(
            key
            for key in self.policy_links
            if not re.fullmatch(r"seed\d+/.+", key) or key.partition("/")[2] not in self.policies
        )
        if stray:
            raise ValueError(
                f"{origin}: run.policy_links names {stray}; a key is seed<s>/<policy> of a policy "
                f"of run.policies ({list(self.policies)})"
            )
