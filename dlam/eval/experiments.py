"""The experiments of ``docs/RESULTS.md``, one config file each (``dlam/configs/experiment/``).

An experiment is data: ``<name>.yaml`` names its store folder (``docs/results/<name>/``), its kind,
the section's title and prose, and the command that made it (``script`` and its ``environment``
variables); ``_order.yaml`` lists every experiment once, in document order. The results document
(:mod:`dlam.recipes.results`) renders from these files and the metrics in the store.

=====================  ===========  ===========================================================
key                    kind         meaning
=====================  ===========  ===========================================================
``name``               both         the store folder, equal to the file name
``kind``               both         ``pretrain`` (a comparison of pretrained encoders) or
                                    ``policy`` (policy evaluations)
``title``              both         the section heading
``description``        both         the section's prose, verbatim
``comparison``         pretrain     whether the section shows the paper-style comparison
``source``             policy       the folder under ``runs/results`` the evaluations come from
``encoder_benchmark``  policy       the pretrain experiment whose collapse verdicts label the
                                    latent streams
``script``             both, opt.   the script of the "Made by" command
``environment``        both, opt.   its environment variables, ``{name: value}`` as strings
=====================  ===========  ===========================================================
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from importlib.resources import files
from pathlib import Path
from typing import TYPE_CHECKING, Any

from omegaconf import OmegaConf

if TYPE_CHECKING:
    from importlib.resources.abc import Traversable

__all__ = ["EXPERIMENT_KINDS", "Experiment", "load_experiments"]

#: The experiment kinds and the keys each requires beyond ``name``, ``kind``, ``title`` and
#: ``description``.
EXPERIMENT_KINDS: dict[str, tuple[str, ...]] = {
    "pretrain": ("comparison",),
    "policy": ("source", "encoder_benchmark"),
}

_COMMON = ("name", "kind", "title", "description")
_OPTIONAL = ("script", "environment")
_ORDER_FILE = "_order.yaml"


@dataclass(frozen=True)
class Experiment:
    """One section of the results document (see the module docstring for the keys)."""

    name: str
    kind: str
    title: str
    description: str
    comparison: bool = False
    source: str | None = None
    encoder_benchmark: str | None = None
    script: str | None = None
    environment: Mapping[str, str] = field(default_factory=dict)

    @classmethod
    def from_dict(cls, values: Mapping[str, Any], *, origin: str) -> Experiment:
        """Build from a file's mapping, refusing what the kind does not take.

        Args:
            values (mapping): the file's top-level keys.

        Keyword Args:
            origin (str): the file, named in every error.

        Raises:
            ValueError: an unknown key, a missing or mistyped one, or an unknown kind; the message
                names ``origin`` and the key.
        """
        kind = values.get("kind")
        if kind not in EXPERIMENT_KINDS:
            raise ValueError(
                f"{origin}: kind is {kind!r}; expected one of {sorted(EXPERIMENT_KINDS)}"
            )
        allowed = (*_COMMON, *EXPERIMENT_KINDS[kind], *_OPTIONAL)
        unknown = [key for key in values if key not in allowed]
        if unknown:
            raise ValueError(
                f"{origin}: unknown key(s) {unknown} for a {kind} experiment; valid keys: "
                f"{list(allowed)}"
            )
        missing = [key for key in (*_COMMON, *EXPERIMENT_KINDS[kind]) if key not in values]
        if missing:
            raise ValueError(f"{origin}: missing key(s) {missing} for a {kind} experiment")
        types = {f.name: (bool if f.name == "comparison" else str) for f in fields(cls)}
        for key, value in values.items():
            if key == "environment":
                if not isinstance(value, Mapping) or not all(
                    isinstance(k, str) and isinstance(v, str) for k, v in value.items()
                ):
                    raise ValueError(
                        f"{origin}: environment must map names to strings, got {value!r}"
                    )
            elif not isinstance(value, types[key]):
                raise ValueError(f"{origin}: {key} must be a {types[key].__name__}, got {value!r}")
        return cls(**values)


def _read(path: Traversable) -> Any:
    """A YAML file's values as hydra reads them (OmegaConf's rules, interpolations resolved)."""
    config = OmegaConf.create(path.read_text(encoding="utf-8"))
    return OmegaConf.to_container(config, resolve=True)


def load_experiments(folder: str | Path | Traversable | None = None) -> tuple[Experiment, ...]:
    """Every experiment of ``folder``, in the document order its ``_order.yaml`` gives.

    Args:
        folder (path, optional): a folder of ``<name>.yaml`` files and one ``_order.yaml``
            (``order:``, a list of the names). Defaults to this package's
            ``dlam/configs/experiment/`` (read through :mod:`importlib.resources`, so from an
            installed wheel too).

    Returns:
        tuple of Experiment: one per file, in document order.

    Raises:
        ValueError: a file is refused by :meth:`Experiment.from_dict`, its ``name`` is not its file
            name, the order does not list every file exactly once, or a policy experiment's
            ``encoder_benchmark`` is not a pretrain experiment before it.
        FileNotFoundError: ``folder`` has no ``_order.yaml``.

    Example::

        >>> from dlam.eval import load_experiments
        >>> load_experiments()[0].name
        'synthetic'
    """
    root = files("dlam.configs") / "experiment" if folder is None else folder
    if isinstance(root, str):
        root = Path(root)
    order_path = root / _ORDER_FILE
    if not order_path.is_file():
        raise FileNotFoundError(f"{order_path}: no such file (the experiments' document order)")
    order_values = _read(order_path)
    order = order_values.get("order") if isinstance(order_values, dict) else None
    if (
        not isinstance(order, list)
        or set(order_values) != {"order"}
        or not all(isinstance(n, str) for n in order)
    ):
        raise ValueError(f"{order_path}: expected one key, order, a list of experiment names")
    repeated = sorted({n for n in order if order.count(n) > 1})
    if repeated:
        raise ValueError(f"{order_path}: lists {repeated} more than once")
    paths = {
        p.name.removesuffix(".yaml"): p
        for p in root.iterdir()
        if p.name.endswith(".yaml") and p.name != _ORDER_FILE
    }
    unlisted, absent = sorted(set(paths) - set(order)), sorted(set(order) - set(paths))
    if unlisted or absent:
        raise ValueError(
            f"{order_path}: does not list the files {unlisted}; lists names without a file {absent}"
        )
    experiments: list[Experiment] = []
    for name in order:
        path = paths[name]
        values = _read(path)
        if not isinstance(values, dict):
            raise ValueError(f"{path}: not a mapping: {values!r}")
        experiment = Experiment.from_dict(values, origin=str(path))
        if experiment.name != name:
            raise ValueError(f"{path}: name is {experiment.name!r}, not the file name {name!r}")
        if experiment.kind == "policy":
            earlier = {e.name for e in experiments if e.kind == "pretrain"}
            if experiment.encoder_benchmark not in earlier:
                raise ValueError(
                    f"{path}: encoder_benchmark {experiment.encoder_benchmark!r} is not a "
                    f"pretrain experiment listed before it in {_ORDER_FILE}"
                )
        experiments.append(experiment)
    return tuple(experiments)
