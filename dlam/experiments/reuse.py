"""Reuse of a finished run: link it in place of a new run once their configs are checked equal.

A run of an experiment may be the identical run of another experiment (``links`` and
``policy_links`` of the run definition). Instead of training it again, the runner links its folder
to the finished run, after checking that the finished run's saved config (``.hydra/config.yaml``)
is the config the new run would be trained with, ``output_dir`` aside. The new run's config is
what its recipe (pretraining, policy training or policy evaluation) resolves for its overrides
(``--cfg job``); keys naming folders that may differ only by a link (an evaluation's
``checkpoint``) are compared after resolving links; a key the saved config lacks is a field added
to the code after that run, which matches only when the new run keeps its default (fields are
added with a default that reproduces the old behaviour).
"""

from __future__ import annotations

import os
import subprocess
from collections.abc import Collection, Mapping, Sequence
from pathlib import Path
from typing import Any

from omegaconf import OmegaConf

__all__ = [
    "IGNORED",
    "ReuseRefused",
    "differences",
    "flatten",
    "link_run",
    "saved_config_differences",
]

#: Keys never compared: where a run writes, and on how many CPU threads, is not how it was
#: trained.
IGNORED = frozenset({"output_dir", "trainer.num_threads"})
_ABSENT = "<absent>"
_PRETRAIN = "dlam.recipes.pretrain"
_SAVED_CONFIG = Path(".hydra") / "config.yaml"


class ReuseRefused(RuntimeError):
    """A finished run may not stand in for a new one (unfinished, or trained otherwise)."""


def flatten(tree: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """``{"a": {"b": 1}}`` -> ``{"a.b": 1}``."""
    out: dict[str, Any] = {}
    for key, value in tree.items():
        if isinstance(value, Mapping):
            out.update(flatten(value, f"{prefix}{key}."))
        else:
            out[f"{prefix}{key}"] = value
    return out


def differences(
    wanted: Mapping[str, Any],
    saved: Mapping[str, Any],
    defaults: Mapping[str, Any],
    *,
    paths: Collection[str] = (),
) -> list[str]:
    """One line per dotted key on which ``saved`` does not match ``wanted``.

    Args:
        wanted (mapping): the config the new run would be trained with.
        saved (mapping): the finished run's saved config.
        defaults (mapping): the config with the same group choices and no value overrides: the
            value a key the saved config lacks must keep.

    Keyword Args:
        paths (collection of str): dotted keys whose values are folders, equal when they resolve
            to the same folder (:func:`os.path.realpath`).

    Returns:
        list of str: empty when the configs match (:data:`IGNORED` is never compared).
    """
    wanted, saved, defaults = flatten(wanted), flatten(saved), flatten(defaults)
    lines = []
    for key in sorted((wanted.keys() | saved.keys()) - IGNORED):
        want = wanted.get(key, _ABSENT)
        have = saved[key] if key in saved else defaults.get(key, _ABSENT)
        if want == have or (key in paths and _same_folder(want, have)):
            continue
        if key in saved:
            lines.append(f"{key}: wanted {want!r}, the saved run has {saved[key]!r}")
        else:
            lines.append(f"{key}: wanted {want!r}, the saved run predates it (default {have!r})")
    return lines


def _same_folder(a: Any, b: Any) -> bool:
    return isinstance(a, str) and isinstance(b, str) and os.path.realpath(a) == os.path.realpath(b)


def _job_config(
    python: str, module: str, overrides: Sequence[str], env: Mapping[str, str] | None
) -> dict[str, Any]:
    """What the recipe ``module`` resolves for ``overrides`` (``--cfg job``), as plain values."""
    command = [python, "-m", module, *overrides, "--cfg", "job"]
    done = subprocess.run(command, capture_output=True, text=True, env=env, check=False)
    if done.returncode != 0:
        raise ReuseRefused(f"{' '.join(command)} failed ({done.returncode}): {done.stderr}")
    values = OmegaConf.to_container(OmegaConf.create(done.stdout))
    if not isinstance(values, dict):
        raise ReuseRefused(f"{' '.join(command)} printed no config mapping: {done.stdout!r}")
    return values


def saved_config_differences(
    source: str | Path,
    overrides: Sequence[str],
    *,
    python: str,
    env: Mapping[str, str] | None = None,
    module: str = _PRETRAIN,
    paths: Collection[str] = (),
) -> list[str]:
    """How ``source``'s saved config differs from the one ``overrides`` would train with.

    Args:
        source (path): a finished run's folder.
        overrides (sequence of str): the new run's overrides.

    Keyword Args:
        python (str): the interpreter that runs the recipe.
        env (mapping, optional): its environment (default: this process's).
        module (str): the recipe (default: pretraining).
        paths (collection of str): keys compared as folders (see :func:`differences`).

    Returns:
        list of str: one line per differing key (see :func:`differences`); empty when equal.
    """
    groups = [o for o in overrides if "." not in o.partition("=")[0]]
    wanted = _job_config(python, module, overrides, env)
    defaults = _job_config(python, module, groups, env)
    saved = OmegaConf.to_container(OmegaConf.load(Path(source) / _SAVED_CONFIG))
    if not isinstance(saved, dict):
        raise ReuseRefused(f"{Path(source) / _SAVED_CONFIG} is not a config mapping")
    return differences(wanted, saved, defaults, paths=paths)


def link_run(
    directory: str | Path,
    source: str | Path,
    overrides: Sequence[str],
    *,
    python: str,
    env: Mapping[str, str] | None = None,
    module: str = _PRETRAIN,
    paths: Collection[str] = (),
    existing: bool = False,
) -> bool:
    """Link ``directory`` to the finished run ``source`` instead of training it.

    Args:
        directory (path): the new run's folder; nothing happens when it exists already.
        source (path): the finished run (a folder with ``done`` and ``.hydra/config.yaml``).
        overrides (sequence of str): the overrides ``directory`` would be made with.

    Keyword Args:
        python (str): the interpreter that resolves the configs.
        env (mapping, optional): its environment.
        module (str): the recipe of the run (default: pretraining).
        paths (collection of str): keys compared as folders (see :func:`differences`).
        existing (bool): ``directory`` is ``source`` already through a link made before (an
            evaluation inside a linked policy's folder): checked all the same, never linked.

    Returns:
        bool: whether a link was made (``False``: ``directory`` existed).

    Raises:
        ReuseRefused: ``source`` is not finished, or was made with another config (the message
            lists every differing key), or, with ``existing``, ``directory`` is not ``source``.
    """
    directory, source = Path(directory), Path(source)
    if existing:
        if os.path.realpath(directory) != os.path.realpath(source):
            raise ReuseRefused(f"{directory} is not {source} through a link")
    elif directory.exists():
        return False
    if not (source / "done").exists():
        raise ReuseRefused(f"{source} is not a finished run (no {source / 'done'})")
    lines = saved_config_differences(
        source, overrides, python=python, env=env, module=module, paths=paths
    )
    if lines:
        raise ReuseRefused(
            f"{source} was made with another config than {directory} would be:\n" + "\n".join(lines)
        )
    if existing:
        return False
    directory.parent.mkdir(parents=True, exist_ok=True)
    os.symlink(os.path.realpath(source), directory)
    return True
