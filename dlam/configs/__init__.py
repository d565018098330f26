"""The hydra configs of the recipes, shipped inside the package (``pkg://dlam.configs``).

One group per concern (``model/``, ``model_size/``, ``data/``, ``env/``, ``trainer/``, ``optim/``,
``policy/``, ``logger/``, ``benchmark/``) and one primary config per recipe; ``experiment/``
holds one file per experiment of ``docs/RESULTS.md`` (:func:`dlam.experiments.load_experiments`).
The checkout's top-level ``configs`` is a link to this folder.
"""

from __future__ import annotations

from collections.abc import Iterable
from importlib.resources import files
from typing import Any

from omegaconf import OmegaConf

__all__ = ["config_names", "load_yaml"]


def config_names(group: str) -> list[str]:
    """The config names (file names without ``.yaml``) of the group folder ``group``, sorted;
    empty when there is no such folder."""
    folder = files(__name__) / group
    entries = folder.iterdir() if folder.is_dir() else ()
    return sorted(p.name.removesuffix(".yaml") for p in entries if p.name.endswith(".yaml"))


def load_yaml(group: str, name: str, *, drop: Iterable[str] = ()) -> dict[str, Any]:
    """Reads the config ``<group>/<name>.yaml`` of this package as plain Python values.

    The file is found through :mod:`importlib.resources` (so it is read from an installed wheel
    too) and parsed as hydra parses it (OmegaConf's YAML rules), interpolations resolved;
    mappings come back as ``dict`` and sequences as ``list``, in the file's order.

    Args:
        group (str): the config group, a folder of this package (``"env"``, ``"model_size"``).
        name (str): the file name without ``.yaml``.

    Keyword Args:
        drop (iterable of str, optional): top-level keys to leave out, such as hydra's
            ``_target_`` or the per-call arguments a config carries for instantiation. Each must
            be in the file. Defaults to none.

    Returns:
        dict: the file's top-level mapping.

    Raises:
        FileNotFoundError: there is no such file (the message lists the group's files).
        ValueError: the file is not a mapping, or lacks a key of ``drop``.

    Example::

        >>> from dlam.configs import load_yaml
        >>> load_yaml("env", "metaworld_alam", drop=("_target_", "task"))["camera_positions"]
        {'corner2': [0.75, 0.075, 0.7]}
    """
    path = files(__name__) / group / f"{name}.yaml"
    if not path.is_file():
        raise FileNotFoundError(
            f"no config {group}/{name}.yaml; {group}/ holds {config_names(group)}"
        )
    config = OmegaConf.create(path.read_text(encoding="utf-8"))
    values = OmegaConf.to_container(config, resolve=True)
    if not isinstance(values, dict):
        raise ValueError(f"config {group}/{name}.yaml is not a mapping: {values!r}")
    drop = tuple(drop)
    missing = [key for key in drop if key not in values]
    if missing:
        raise ValueError(f"config {group}/{name}.yaml has no {missing}; its keys: {list(values)}")
    return {key: value for key, value in values.items() if key not in drop}
