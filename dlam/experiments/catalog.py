"""The experiments of ``docs/RESULTS.md``, one config file each (``dlam/configs/experiment/``).

An experiment is data: ``<name>.yaml`` names its store folder (``docs/results/<name>/``), its kind,
the section's title and prose, and how it is run (``run:``, a :class:`~dlam.experiments.RunSpec`,
which ``dlam-experiment <name>`` executes); ``_document.yaml`` holds the document's title, its
introduction and the order of the experiments (each listed once).

=====================  ===========  ===========================================================
key                    kind         meaning
=====================  ===========  ===========================================================
``name``               all          the store folder, equal to the file name
``kind``               all          ``pretrain`` (a comparison of pretrained encoders),
                                    ``policy`` (policy evaluations), ``bench`` (benchmark
                                    printouts per kind of CPU) or ``printouts`` (command
                                    printouts, ``<name>.txt``, first line the command)
``title``              all          the section heading
``description``        all          the section's prose, verbatim
``run``                all          the run definition (:class:`~dlam.experiments.RunSpec`)
``made_by``            all          instead of ``run``: the experiment whose run writes this
                                    one's results
``vars``               all, opt.    free values the other keys interpolate (``${vars.data}``,
                                    OmegaConf's syntax); read by nothing else
``comparison``         pretrain     whether the section shows the paper-style comparison
``validation``         pretrain,    the pretrain experiment listed before it whose checkpoints
                       opt.         this one evaluates on a test split: the section sets the two
                                    side by side (refused unless the checkpoints are the same)
``source``             policy       the folder under ``runs/results`` the evaluations come from
``encoder_benchmark``  policy, opt. the pretrain experiment whose collapse verdicts label the
                                    latent streams (absent: action-only policies only)
``cpu_kinds``          bench        ``{cpu kind: {heading, note}}``: how the section names each
                                    kind of CPU (:func:`dlam.bench.timing.cpu_kind`)
=====================  ===========  ===========================================================
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from importlib.resources import files
from pathlib import Path
from typing import TYPE_CHECKING, Any

from omegaconf import OmegaConf

from dlam.experiments.spec import RunSpec

if TYPE_CHECKING:
    from importlib.resources.abc import Traversable

__all__ = [
    "EXPERIMENT_KINDS",
    "Document",
    "Experiment",
    "experiment_folder",
    "load_document",
    "load_experiment",
    "load_experiments",
]

#: The experiment kinds and the keys each requires beyond ``name``, ``kind``, ``title`` and
#: ``description``.
EXPERIMENT_KINDS: dict[str, tuple[str, ...]] = {
    "pretrain": ("comparison",),
    "policy": ("source",),
    "bench": ("cpu_kinds",),
    "printouts": (),
}

_COMMON = ("name", "kind", "title", "description")
_OPTIONAL = ("run", "made_by", "vars")
#: Keys a kind may give and need not (an action-only policy experiment has no encoders).
_KIND_OPTIONAL: dict[str, tuple[str, ...]] = {
    "policy": ("encoder_benchmark",),
    "pretrain": ("validation",),
}
_DOCUMENT_FILE = "_document.yaml"


@dataclass(frozen=True)
class Experiment:
    """One section of the results document and how it is run (see the module docstring)."""

    name: str
    kind: str
    title: str
    description: str
    comparison: bool = False
    source: str | None = None
    encoder_benchmark: str | None = None
    validation: str | None = None
    cpu_kinds: Mapping[str, Mapping[str, str]] = field(default_factory=dict)
    run: RunSpec | None = None
    made_by: str | None = None

    @classmethod
    def from_dict(cls, values: Mapping[str, Any], *, origin: str) -> Experiment:
        """Build from a file's mapping, refusing what the kind does not take.

        Args:
            values (mapping): the file's top-level keys (interpolations resolved).

        Keyword Args:
            origin (str): the file, named in every error.

        Raises:
            ValueError: an unknown key, a missing or mistyped one, an unknown kind, or neither or
                both of ``run`` and ``made_by``; the message names ``origin`` and the key.
        """
        kind = values.get("kind")
        if kind not in EXPERIMENT_KINDS:
            raise ValueError(
                f"{origin}: kind is {kind!r}; expected one of {sorted(EXPERIMENT_KINDS)}"
            )
        allowed = (*_COMMON, *EXPERIMENT_KINDS[kind], *_KIND_OPTIONAL.get(kind, ()), *_OPTIONAL)
        unknown = [key for key in values if key not in allowed]
        if unknown:
            raise ValueError(
                f"{origin}: unknown key(s) {unknown} for a {kind} experiment; valid keys: "
                f"{list(allowed)}"
            )
        missing = [key for key in (*_COMMON, *EXPERIMENT_KINDS[kind]) if key not in values]
        if missing:
            raise ValueError(f"{origin}: missing key(s) {missing} for a {kind} experiment")
        if ("run" in values) == ("made_by" in values):
            raise ValueError(f"{origin}: give either run (how it is run) or made_by, not both")
        kwargs = {k: v for k, v in values.items() if k not in ("vars", "run", "cpu_kinds")}
        for key, value in kwargs.items():
            wanted = bool if key == "comparison" else str
            if not isinstance(value, wanted):
                raise ValueError(f"{origin}: {key} must be a {wanted.__name__}, got {value!r}")
        if "cpu_kinds" in values:
            kinds = values["cpu_kinds"]
            if not isinstance(kinds, Mapping) or not all(
                isinstance(v, Mapping) and set(v) == {"heading", "note"} for v in kinds.values()
            ):
                raise ValueError(f"{origin}: cpu_kinds must map kinds to {{heading, note}}")
            kwargs["cpu_kinds"] = {str(k): dict(v) for k, v in kinds.items()}
        if "run" in values:
            kwargs["run"] = RunSpec.from_dict(values["run"], origin=origin)
        return cls(**kwargs)


@dataclass(frozen=True)
class Document:
    """``_document.yaml``: the results document's frame.

    Attributes:
        title (str): the document's heading.
        intro (str): the paragraph under it; ``{store}`` is replaced by the store folder.
        order (tuple of str): every experiment once, in document order.
    """

    title: str
    intro: str
    order: tuple[str, ...]


def experiment_folder() -> Traversable:
    """This package's ``dlam/configs/experiment/`` (read through :mod:`importlib.resources`, so
    from an installed wheel too)."""
    return files("dlam.configs") / "experiment"


def _root(folder: str | Path | Traversable | None) -> Traversable | Path:
    if folder is None:
        return experiment_folder()
    return Path(folder) if isinstance(folder, str) else folder


def _read(path: Traversable | Path, overrides: Mapping[str, Any] | None = None) -> Any:
    """A YAML file's values as hydra reads them (OmegaConf's rules, interpolations resolved
    after ``overrides``, ``{dotted key: value}``, are applied)."""
    config = OmegaConf.create(path.read_text(encoding="utf-8"))
    for key, value in (overrides or {}).items():
        OmegaConf.update(config, key, value, merge=False)
    return OmegaConf.to_container(config, resolve=True)


def load_document(folder: str | Path | Traversable | None = None) -> Document:
    """The ``_document.yaml`` of ``folder`` (default: this package's experiment folder).

    Raises:
        FileNotFoundError: there is no ``_document.yaml``.
        ValueError: its keys are not exactly ``title``, ``intro`` and ``order`` (a list of
            names, each once).
    """
    path = _root(folder) / _DOCUMENT_FILE
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such file (the document's title, intro and order)")
    values = _read(path)
    if not isinstance(values, dict) or set(values) != {"title", "intro", "order"}:
        raise ValueError(f"{path}: expected the keys title, intro and order")
    order = values["order"]
    if not isinstance(order, list) or not all(isinstance(n, str) for n in order):
        raise ValueError(f"{path}: order must be a list of experiment names")
    repeated = sorted({n for n in order if order.count(n) > 1})
    if repeated:
        raise ValueError(f"{path}: lists {repeated} more than once")
    return Document(title=str(values["title"]), intro=str(values["intro"]), order=tuple(order))


def _experiment_paths(root: Traversable | Path) -> dict[str, Traversable | Path]:
    return {
        p.name.removesuffix(".yaml"): p
        for p in root.iterdir()
        if p.name.endswith(".yaml") and not p.name.startswith("_")
    }


def load_experiment(
    name: str,
    folder: str | Path | Traversable | None = None,
    *,
    overrides: Mapping[str, Any] | None = None,
) -> Experiment:
    """One experiment file, ``<folder>/<name>.yaml``.

    Args:
        name (str): the experiment.
        folder (path, optional): defaults to this package's experiment folder.

    Keyword Args:
        overrides (mapping, optional): ``{dotted key: value}`` set before interpolations are
            resolved (``{"run.seeds": [0]}``), so that values interpolating them follow.

    Raises:
        ValueError: no such experiment (the message lists them), or the file is refused by
            :meth:`Experiment.from_dict`, or its ``name`` is not its file name.
    """
    paths = _experiment_paths(_root(folder))
    if name not in paths:
        raise ValueError(f"unknown experiment {name!r}; valid experiments: {sorted(paths)}")
    values = _read(paths[name], overrides)
    if not isinstance(values, dict):
        raise ValueError(f"{paths[name]}: not a mapping: {values!r}")
    experiment = Experiment.from_dict(values, origin=str(paths[name]))
    if experiment.name != name:
        raise ValueError(f"{paths[name]}: name is {experiment.name!r}, not the file name {name!r}")
    return experiment


def load_experiments(folder: str | Path | Traversable | None = None) -> tuple[Experiment, ...]:
    """Every experiment of ``folder``, in the document order its ``_document.yaml`` gives.

    Args:
        folder (path, optional): a folder of ``<name>.yaml`` files and one ``_document.yaml``.
            Defaults to this package's ``dlam/configs/experiment/``.

    Returns:
        tuple of Experiment: one per file, in document order.

    Raises:
        ValueError: a file is refused by :func:`load_experiment`, the order does not list every
            file exactly once, a policy experiment's ``encoder_benchmark`` or a pretrain
            experiment's ``validation`` (when given) is not a pretrain experiment before it, or
            a ``made_by`` names no experiment with a run.
        FileNotFoundError: ``folder`` has no ``_document.yaml``.

    Example::

        >>> from dlam.experiments import load_experiments
        >>> load_experiments()[0].name
        'synthetic'
    """
    root = _root(folder)
    document = load_document(root)
    paths = _experiment_paths(root)
    unlisted = sorted(set(paths) - set(document.order))
    absent = sorted(set(document.order) - set(paths))
    if unlisted or absent:
        raise ValueError(
            f"{root / _DOCUMENT_FILE}: does not list the files {unlisted}; lists names without a "
            f"file {absent}"
        )
    experiments: list[Experiment] = []
    for name in document.order:
        experiment = load_experiment(name, root)
        earlier = {e.name for e in experiments if e.kind == "pretrain"}
        for key in ("encoder_benchmark", "validation"):
            named = getattr(experiment, key)
            if named is not None and named not in earlier:
                raise ValueError(
                    f"{paths[name]}: {key} {named!r} is not a pretrain experiment listed "
                    f"before it in {_DOCUMENT_FILE}"
                )
        experiments.append(experiment)
    with_run = {e.name for e in experiments if e.run is not None}
    for experiment in experiments:
        if experiment.made_by is not None and experiment.made_by not in with_run:
            raise ValueError(
                f"{paths[experiment.name]}: made_by {experiment.made_by!r} is not an experiment "
                f"with a run; those are {sorted(with_run)}"
            )
    return tuple(experiments)
