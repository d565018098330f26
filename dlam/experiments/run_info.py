"""``run_info.json``: where, when and how an experiment ran, next to its runs.

Keys: ``started`` (UTC, ISO 8601), ``commit`` (short hash of the checkout), ``dirty`` (tracked
files changed), ``hardware`` (CPU model and cores, or the GPU), ``threads`` (``OMP_NUM_THREADS``
of the runs, else torch's thread count), ``torch`` (version), ``precision`` (what
``precision=auto``, every recipe's default, chooses on this machine, and why) and ``settings``
(the run definition's ``run_info``, ``{name: value}``).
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

__all__ = ["collect_run_info", "write_run_info"]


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
        "commit": _shell("git rev-parse --short HEAD"),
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
