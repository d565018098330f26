"""``run_info.json``: where, when and how an experiment ran, next to its runs.

Keys: ``started`` (UTC, ISO 8601), ``commit`` (short hash of the checkout), ``dirty`` (tracked
files changed), ``hardware`` (CPU model and cores, or the GPU), ``threads`` (``OMP_NUM_THREADS``
of the runs, else torch's thread count), ``torch`` (version), ``precision`` (what
``precision=auto``, every recipe's default, chooses on this machine, and why) and ``settings``
(the run definition's ``run_info``, ``{name: value}``).

The experiment's file is rewritten by every invocation of the runner; each run it launches gets
its own (:func:`record_launch`, ``<run folder>/run_info.json``), which the results' gather reads
(:func:`run_made`, :func:`merge_made`) so that a seed or a policy made by an earlier invocation
keeps its own commit and start.
"""

from __future__ import annotations

import json
import os
import platform
import subprocess
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

__all__ = [
    "PROVENANCE_FIELDS",
    "RUN_INFO",
    "MixedPrecision",
    "collect_run_info",
    "merge_made",
    "precision_name",
    "record_launch",
    "run_made",
    "write_run_info",
]

#: The file name, in an experiment's folder and in each run folder the runner launched.
RUN_INFO = "run_info.json"
#: The fields that say how and where something was made (a seed's or a policy's ``made``).
PROVENANCE_FIELDS = ("commit", "dirty", "started", "hardware", "threads", "torch", "precision")


class MixedPrecision(ValueError):
    """The runs merged into one provenance ran in different precisions."""


def _shell(command: str) -> str | None:
    """A shell command's stripped output (``None`` when it cannot start)."""
    try:
        return subprocess.run(command, shell=True, capture_output=True, text=True).stdout.strip()
    except OSError:
        return None


def collect_run_info(
    settings: Mapping[str, str], env: Mapping[str, str] | None = None
) -> dict[str, Any]:
    """The ``run_info.json`` mapping for ``settings`` on this machine and checkout.

    Args:
        settings (mapping): the experiment's settings.
        env (mapping, optional): the environment of the runs (its ``OMP_NUM_THREADS`` is the
            ``threads`` entry); defaults to this process's.
    """
    import torch

    from dlam.precision import resolve_precision

    env = os.environ if env is None else env
    cpu = _shell("lscpu | sed -n 's/^Model name: *//p'") or platform.processor()
    cuda = torch.cuda.is_available()
    return {
        "started": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "commit": _shell("git rev-parse --short HEAD") or None,  # None: not in a checkout
        "dirty": bool(_shell("git status --porcelain --untracked-files=no")),
        "hardware": f"{torch.cuda.get_device_name()}, {cpu}"
        if cuda
        else f"{cpu}, {os.cpu_count()} cores, no GPU",
        "threads": int(env.get("OMP_NUM_THREADS", 0)) or torch.get_num_threads(),
        "torch": torch.__version__,
        "precision": resolve_precision(
            "auto", "cuda" if cuda else "cpu", announce=False
        ).describe(),
        "settings": dict(settings),
    }


def write_run_info(
    path: str | Path, settings: Mapping[str, str], env: Mapping[str, str] | None = None
) -> Path:
    """Write :func:`collect_run_info` to ``path`` (its folder created); returns ``path``.

    An experiment continued in parts (``--only``, a rerun after a crash) keeps the ``started``
    of the file already there when its settings are the same; the other fields are this
    invocation's.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    info = collect_run_info(settings, env)
    if path.is_file():
        earlier = json.loads(path.read_text())
        if earlier.get("settings") == info["settings"] and earlier.get("started"):
            info["started"] = earlier["started"]
    path.write_text(json.dumps(info, indent=2))
    return path


def _joined(values: list[Any], sep: str) -> Any:
    """The distinct ``values`` other than ``None`` (each may already be ``sep``-joined), in order,
    joined by ``sep``; the value itself when there is one, ``None`` when there is none."""
    parts: list[Any] = []
    for value in values:
        for part in value.split(sep) if isinstance(value, str) else [value]:
            if part is not None and part not in parts:
                parts.append(part)
    if not parts:
        return None
    return parts[0] if len(parts) == 1 else sep.join(str(p) for p in parts)


def _thread_counts(values: list[Any]) -> Any:
    """The distinct thread counts of ``values`` (ints or ``"1, 2"`` strings), ascending: one as
    an int, several as ``"1, 2"``, none as ``None``."""
    counts = sorted({int(t) for v in values for t in str(v).split(", ") if t.isdigit()})
    return _joined(counts, ", ")


def _precisions(made: Mapping[str, Any]) -> list[Any]:
    """A record's precision descriptions (a run resumed in another precision holds a list)."""
    precision = made.get("precision")
    return list(precision) if isinstance(precision, list) else [precision]


def precision_name(description: Mapping[str, Any] | None) -> str:
    """What a precision description says the passes ran in (``"fp32"``, ``"bf16"``; ``"None"``
    when not recorded): two machines may give different reasons for the same precision."""
    return str((description or {}).get("precision"))


def record_launch(
    directory: str | Path, settings: Mapping[str, str], env: Mapping[str, str] | None = None
) -> Path:
    """Write ``<directory>/run_info.json`` for a launch of the run in ``directory``: this
    invocation's :func:`collect_run_info`, except that a run launched before (a resume) keeps
    its first ``started``, lists the commits (``"a1b2c3d, e4f5a6b"``), thread counts, hardware
    and torch versions of all its launches, is ``dirty`` when any launch was, and holds the list
    of its launches' precisions when they differ (which :func:`merge_made` refuses); returns the
    file."""
    path = Path(directory) / RUN_INFO
    path.parent.mkdir(parents=True, exist_ok=True)
    info = collect_run_info(settings, env)
    if path.is_file():
        earlier = json.loads(path.read_text())
        info["started"] = earlier.get("started") or info["started"]
        info["commit"] = _joined([earlier.get("commit"), info["commit"]], ", ")
        info["dirty"] = bool(earlier.get("dirty")) or info["dirty"]
        info["threads"] = _thread_counts([earlier.get("threads"), info["threads"]])
        for key in ("hardware", "torch"):
            info[key] = _joined([earlier.get(key), info[key]], "; ")
        precisions = _precisions(earlier)
        if precision_name(info["precision"]) not in map(precision_name, precisions):
            info["precision"] = [*precisions, info["precision"]]
        elif len(precisions) > 1:
            info["precision"] = precisions
    path.write_text(json.dumps(info, indent=2) + "\n")
    return path


def run_made(directory: str | Path) -> dict[str, Any] | None:
    """The :data:`PROVENANCE_FIELDS` of the run in ``directory`` (``None`` when it has no
    ``run_info.json``: made before runs recorded their own, or not by the runner)."""
    path = Path(directory) / RUN_INFO
    if not path.is_file():
        return None
    info = json.loads(path.read_text())
    return {key: info.get(key) for key in PROVENANCE_FIELDS}


def merge_made(mades: list[dict[str, Any]]) -> dict[str, Any]:
    """One provenance for several runs (a seed's pretraining runs and comparison, a policy's
    training and evaluation): the earliest start, every distinct commit, hardware, torch and
    thread count, ``dirty`` when any was.

    Raises:
        MixedPrecision: the runs ran in different precisions (results of one table may not).
        ValueError: ``mades`` is empty.
    """
    if not mades:
        raise ValueError("no provenance to merge")
    precisions = [p for m in mades for p in _precisions(m)]
    names = sorted({precision_name(p) for p in precisions})
    if len(names) > 1:
        raise MixedPrecision(f"runs of one result ran in different precisions: {names}")
    starts = [m["started"] for m in mades if m.get("started")]
    threads = _thread_counts([m.get("threads") for m in mades])
    return {
        "commit": _joined([m.get("commit") for m in mades], ", "),
        "dirty": any(bool(m.get("dirty")) for m in mades),
        "started": min(starts) if starts else None,
        "hardware": _joined([m.get("hardware") for m in mades], "; "),
        "threads": threads,
        "torch": _joined([m.get("torch") for m in mades], "; "),
        "precision": precisions[0],
    }
