"""Run an experiment's steps (:func:`execute`): each recipe in its own process, one thread.

A :class:`~dlam.experiments.plan.Command` is skipped when its folder holds ``done``; otherwise its
folder is created, the recipe runs (``python -m dlam.recipes.<recipe> overrides...``), and on
success ``wall_s`` (whole seconds) and ``done`` are written. Pretraining and policy training pass
``resume=true``, so a killed run continues from its last checkpoint when started again. A failing
command stops the experiment.
"""

from __future__ import annotations

import os
import shlex
import shutil
import subprocess
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

from dlam.experiments.plan import Command, Link, Printout, Require, RunInfo, Step
from dlam.experiments.reuse import link_run
from dlam.experiments.run_info import write_run_info
from dlam.experiments.spec import RunSpec

__all__ = ["ONE_THREAD", "StepFailed", "child_environment", "execute"]

#: Set for every command, whatever the caller's environment holds.
ONE_THREAD = {"OMP_NUM_THREADS": "1", "PYTHONUNBUFFERED": "1"}


class StepFailed(RuntimeError):
    """A step's command exited with an error, or a run it needs is not finished."""


def child_environment(spec: RunSpec, base: Mapping[str, str] | None = None) -> dict[str, str]:
    """The environment of the experiment's commands: ``base`` (default: this process's), the run
    definition's ``env`` where ``base`` lacks the name, and :data:`ONE_THREAD`."""
    env = dict(os.environ if base is None else base)
    for key, value in spec.env.items():
        env.setdefault(key, value)
    env.update(ONE_THREAD)
    return env


def _run_timed(step: Command, python: str, env: Mapping[str, str], log: Callable) -> None:
    directory = Path(step.directory)
    if (directory / "done").exists():
        log(f"[dlam-experiment] {step.name}: done, skipped")
        return
    directory.mkdir(parents=True, exist_ok=True)
    command = [python, "-m", step.module, *step.args]
    log(f"[dlam-experiment] {step.name}: {shlex.join(command)}")
    start = int(time.time())
    returncode = subprocess.run(command, env=env, check=False).returncode
    if returncode != 0:
        raise StepFailed(f"{step.name}: {shlex.join(command)} exited with {returncode}")
    (directory / "wall_s").write_text(f"{int(time.time()) - start}\n")
    (directory / "done").touch()


def _printout(step: Printout, python: str, env: Mapping[str, str], log: Callable) -> None:
    path = Path(step.path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w") as out:
        out.write(step.first_line + "\n")
        out.flush()
        command = [python, "-m", step.module, *step.args]
        returncode = subprocess.run(command, env=env, stdout=out, check=False).returncode
    if returncode != 0:
        raise StepFailed(f"{step.name}: {shlex.join(command)} exited with {returncode}")
    lines = path.read_text().splitlines()
    log(lines[-1] if lines else "")


def execute(
    spec: RunSpec,
    steps: Sequence[Step],
    *,
    python: str = sys.executable,
    base_env: Mapping[str, str] | None = None,
    log: Callable[[str], object] = print,
) -> None:
    """Run ``steps`` of ``spec`` (from :func:`dlam.experiments.plan`) in order.

    Args:
        spec (RunSpec): the run definition (its ``env``).
        steps (sequence of steps): what to run.

    Keyword Args:
        python (str): the interpreter of the recipes (default: this one).
        base_env (mapping, optional): the environment to start from (default: this process's).
        log (callable): receives one line per step.

    Raises:
        StepFailed: a command failed or a required run is not finished.
        dlam.experiments.ReuseRefused: a link's finished run is unfinished or trained otherwise.
    """
    env = child_environment(spec, base_env)
    for step in steps:
        if isinstance(step, Require):
            if not (Path(step.directory) / "done").exists():
                raise StepFailed(
                    f"{step.name}: {step.directory} is not a finished run; run the experiment "
                    "that makes it first"
                )
        elif isinstance(step, RunInfo):
            write_run_info(step.path, step.settings, env)
            for copy in step.copies:
                Path(copy).parent.mkdir(parents=True, exist_ok=True)
                shutil.copyfile(step.path, copy)
        elif isinstance(step, Link):
            linked = link_run(
                step.directory,
                step.source,
                step.args,
                python=python,
                env=env,
                module=step.module,
                paths=step.paths,
                existing=step.existing,
            )
            if linked:
                log(f"[dlam-experiment] {step.name}: linked to {step.source}")
            elif step.existing:
                log(f"[dlam-experiment] {step.name}: {step.source} reused, its config checked")
        elif isinstance(step, Printout):
            _printout(step, python, env, log)
        else:
            _run_timed(step, python, env, log)
