"""Run an experiment's steps (:func:`execute`): each recipe in its own process.

A :class:`~dlam.experiments.plan.Command` is skipped when its folder holds ``done``; otherwise its
folder is created, its own ``run_info.json`` is written
(:func:`~dlam.experiments.run_info.record_launch`: this invocation's commit and machine, the
experiment's settings), the recipe runs (``python -m dlam.recipes.<recipe> overrides...``), and on
success ``wall_s`` (whole seconds) and ``done`` are written. Pretraining and policy training pass
``resume=true``, so a killed run continues from its last checkpoint when started again; its
``wall_s`` is then the sum of its launches (each launch that ends, by success, failure or an
interrupted runner, adds its seconds to ``wall_s_parts``). A launch that the runner could not see
end (the runner itself killed, the machine gone) leaves ``launched`` behind; the next launch then
marks the run's wall time unknown (``wall_s_unknown``, and no ``wall_s`` is written). A failing
command stops the experiment, and so does a command whose required runs (``Command.requires``: a
labelling's encoder, made by another experiment) lack ``done``: it is not launched.

With ``jobs`` > 1, consecutive commands of the recipes in :data:`SIDE_BY_SIDE` form a group that
runs side by side on ``jobs × threads`` CPU cores, each command with its output in
``<folder>/output.log``; any other step (a collection, a comparison, a printout, a link) waits for
the group to end and the group for it. Inside a group a command waits for the earlier commands
whose folders it reads (``Command.reads``: a training the labels, an evaluation the checkpoint)
and for its cores (``Command.cores``: its threads, or an evaluation's workers; at most all of
them); commands start in plan order, none passing a ready one that waits for cores.
A failing run of a group lets the runs already started finish (their work is kept), starts no
more, and then stops the experiment.
"""

from __future__ import annotations

import functools
import os
import shlex
import shutil
import subprocess
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from dlam.experiments.plan import Command, Link, Printout, Require, RunInfo, Step
from dlam.experiments.reuse import link_run
from dlam.experiments.run_info import record_launch, write_run_info
from dlam.experiments.spec import RunSpec

__all__ = [
    "LAUNCHED",
    "SIDE_BY_SIDE",
    "WALL_PARTS",
    "WALL_UNKNOWN",
    "StepFailed",
    "child_environment",
    "execute",
]

#: The recipes whose consecutive commands may run side by side (``execute(..., jobs=N)``): each
#: writes only its own folder and reads those of earlier steps named in ``Command.reads``.
SIDE_BY_SIDE = frozenset(
    {
        "dlam.recipes.pretrain",
        "dlam.recipes.train_policy",
        "dlam.recipes.label",
        "dlam.recipes.evaluate_policy",
    }
)
#: Where a command run side by side writes its stdout and stderr, inside its folder.
OUTPUT_LOG = "output.log"
#: In a command's folder: the seconds of its earlier launches that ended (see the module doc).
WALL_PARTS = "wall_s_parts"
#: In a command's folder while a launch runs: its start (epoch seconds).
LAUNCHED = "launched"
#: In a command's folder: a launch ended unseen, so the run's wall time is not known.
WALL_UNKNOWN = "wall_s_unknown"


class StepFailed(RuntimeError):
    """A step's command exited with an error, or a run it needs is not finished."""


def child_environment(
    spec: RunSpec, base: Mapping[str, str] | None = None, *, threads: int = 1
) -> dict[str, str]:
    """The environment of the experiment's commands: ``base`` (default: this process's), the run
    definition's ``env`` where ``base`` lacks the name, ``OMP_NUM_THREADS=threads`` and
    unbuffered Python output, whatever ``base`` holds."""
    env = dict(os.environ if base is None else base)
    for key, value in spec.env.items():
        env.setdefault(key, value)
    env.update({"OMP_NUM_THREADS": str(threads), "PYTHONUNBUFFERED": "1"})
    return env


def _finished(step: Command, log: Callable) -> bool:
    if (Path(step.directory) / "done").exists():
        log(f"[dlam-experiment] {step.name}: done, skipped")
        return True
    return False


def _unfinished_requirements(step: Command) -> str | None:
    """Why ``step`` may not launch (a run it requires lacks ``done``), or ``None``."""
    missing = [d for d in step.requires if not (Path(d) / "done").is_file()]
    if not missing:
        return None
    return (
        f"{step.name}: {', '.join(missing)} not a finished run (no done): run the experiment "
        "that makes it to its end first"
    )


def _command(step: Command, python: str, log: Callable, *, where: str = "") -> list[str]:
    Path(step.directory).mkdir(parents=True, exist_ok=True)
    command = [python, "-m", step.module, *step.args]
    log(f"[dlam-experiment] {step.name}: {shlex.join(command)}{where}")
    return command


def _now() -> int:
    return int(time.time())


#: Records a launch's provenance in the run's folder (:func:`record_launch` with the settings).
Recorder = Callable[[Path], object]


def _launch(step: Command, record: Recorder) -> int:
    """Record a launch of ``step`` in its folder; returns its start."""
    directory = Path(step.directory)
    record(directory)
    if (directory / LAUNCHED).exists():  # the last launch ended unseen: its length is lost
        (directory / WALL_UNKNOWN).touch()
    start = _now()
    (directory / LAUNCHED).write_text(f"{start}\n")
    return start


def _end_launch(step: Command, start: int) -> int:
    """Add the launch begun at ``start`` to the folder's seconds; returns their sum."""
    directory = Path(step.directory)
    parts = directory / WALL_PARTS
    total = (int(parts.read_text()) if parts.is_file() else 0) + _now() - start
    parts.write_text(f"{total}\n")
    (directory / LAUNCHED).unlink(missing_ok=True)
    return total


def _mark_done(step: Command, start: int) -> None:
    directory = Path(step.directory)
    total = _end_launch(step, start)
    if not (directory / WALL_UNKNOWN).exists():
        (directory / "wall_s").write_text(f"{total}\n")
    (directory / "done").touch()


def _failure(step: Command | Printout, command: Sequence[str], returncode: int) -> str:
    return f"{step.name}: {shlex.join(command)} exited with {returncode}"


def _run_timed(
    step: Command, python: str, env: Mapping[str, str], log: Callable, record: Recorder
) -> None:
    if _finished(step, log):
        return
    if (refusal := _unfinished_requirements(step)) is not None:
        raise StepFailed(refusal)
    command = _command(step, python, log)
    start = _launch(step, record)
    try:
        returncode = subprocess.run(command, env=env, check=False).returncode
    except BaseException:  # interrupted: the launch ends here
        _end_launch(step, start)
        raise
    if returncode != 0:
        _end_launch(step, start)
        raise StepFailed(_failure(step, command, returncode))
    _mark_done(step, start)


def _needs(step: Command, earlier: Sequence[Command]) -> set[str]:
    """The names of the ``earlier`` commands whose folders ``step`` reads (``Command.reads``)."""
    return {e.name for e in earlier if e.directory in step.reads}


def _run_side_by_side(
    group: Sequence[Command],
    python: str,
    env: Mapping[str, str],
    log: Callable,
    cores: int,
    record: Recorder,
) -> None:
    """Run ``group``'s unfinished commands on ``cores`` CPU cores (see the module doc)."""
    needs = {step.name: _needs(step, group[:i]) for i, step in enumerate(group)}
    waiting = [step for step in group if not _finished(step, log)]
    unfinished = {step.name for step in waiting}
    running: list[tuple[subprocess.Popen, Command, list[str], int, Any, int]] = []
    failures: list[str] = []
    try:
        while running or (waiting and not failures):
            busy = sum(entry[-1] for entry in running)
            for step in [] if failures else list(waiting):
                if needs[step.name] & unfinished:
                    continue  # an earlier run it reads has not finished
                want = min(step.cores, cores)
                if busy + want > cores:
                    break  # the first ready command waits for its cores; no later one passes it
                waiting.remove(step)
                if (refusal := _unfinished_requirements(step)) is not None:
                    failures.append(refusal)
                    log(f"[dlam-experiment] {refusal}; no further run of the group starts")
                    break
                output = Path(step.directory) / OUTPUT_LOG
                command = _command(step, python, log, where=f" (output: {output})")
                out = open(output, "a")  # noqa: SIM115 - closed when the process ends
                start = _launch(step, record)
                process = subprocess.Popen(command, env=env, stdout=out, stderr=subprocess.STDOUT)
                running.append((process, step, command, start, out, want))
                busy += want
            time.sleep(0.2)
            for entry in [entry for entry in running if entry[0].poll() is not None]:
                process, step, command, start, out, _ = entry
                running.remove(entry)
                out.close()
                if process.returncode == 0:
                    _mark_done(step, start)
                    unfinished.discard(step.name)
                    log(f"[dlam-experiment] {step.name}: finished")
                else:
                    _end_launch(step, start)
                    failures.append(_failure(step, command, process.returncode))
                    log(f"[dlam-experiment] {failures[-1]}; no further run of the group starts")
    finally:
        for process, step, _, start, out, _ in running:  # interrupted: they resume when rerun
            process.terminate()
            process.wait()
            _end_launch(step, start)
            out.close()
    if failures:
        raise StepFailed("; ".join(failures))


def _groups(steps: Sequence[Step], jobs: int) -> list[list[Step]]:
    """``steps`` in order, consecutive commands of :data:`SIDE_BY_SIDE` recipes together."""
    groups: list[list[Step]] = []
    for step in steps:
        previous = groups[-1][-1] if groups else None
        if (
            jobs > 1
            and isinstance(step, Command)
            and isinstance(previous, Command)
            and step.module in SIDE_BY_SIDE
            and previous.module in SIDE_BY_SIDE
        ):
            groups[-1].append(step)
        else:
            groups.append([step])
    return groups


def _printout(step: Printout, python: str, env: Mapping[str, str], log: Callable) -> None:
    path = Path(step.path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w") as out:
        out.write(step.first_line + "\n")
        out.flush()
        command = [python, "-m", step.module, *step.args]
        returncode = subprocess.run(command, env=env, stdout=out, check=False).returncode
    if returncode != 0:
        raise StepFailed(_failure(step, command, returncode))
    lines = path.read_text().splitlines()
    log(lines[-1] if lines else "")


def execute(
    spec: RunSpec,
    steps: Sequence[Step],
    *,
    python: str = sys.executable,
    base_env: Mapping[str, str] | None = None,
    log: Callable[[str], object] = print,
    jobs: int = 1,
    threads: int = 1,
) -> None:
    """Run ``steps`` of ``spec`` (from :func:`dlam.experiments.plan`) in order.

    Args:
        spec (RunSpec): the run definition (its ``env``).
        steps (sequence of steps): what to run.

    Keyword Args:
        python (str): the interpreter of the recipes (default: this one).
        base_env (mapping, optional): the environment to start from (default: this process's).
        log (callable): receives one line per step.
        jobs (int): how many commands of the :data:`SIDE_BY_SIDE` recipes may run at once at
            ``threads`` each: their group shares ``jobs × threads`` cores (default 1: one step at
            a time, its output on this process's).
        threads (int): ``OMP_NUM_THREADS`` of every command (default 1); the steps' own thread
            options come from :func:`~dlam.experiments.plan`'s ``threads``, which should match.

    Raises:
        StepFailed: a command failed or a required run is not finished.
        dlam.experiments.ReuseRefused: a link's finished run is unfinished or trained otherwise.
    """
    if jobs < 1 or threads < 1:
        raise ValueError(f"jobs and threads must be at least 1, got {jobs} and {threads}")
    env = child_environment(spec, base_env, threads=threads)
    settings = next((s.settings for s in steps if isinstance(s, RunInfo)), {})
    record = functools.partial(record_launch, settings=settings, env=env)
    for group in _groups(steps, jobs):
        if len(group) > 1:
            _run_side_by_side(group, python, env, log, jobs * threads, record)
            continue
        (step,) = group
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
            _run_timed(step, python, env, log, record)
