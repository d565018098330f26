"""Jobs over persistent worker processes that survive a crashed or hung worker.

Each worker builds its state once (``init(*init_args)``, e.g. load a policy) and then runs one job
at a time (``run(state, job)``). The dispatcher hands a job to an idle worker and waits on every
busy worker's pipe and process sentinel. When a worker dies mid-job (segfault, OOM kill, MuJoCo
abort) or exceeds ``timeout_s``, exactly that job is reported as a :class:`JobFailure` with the
reason, the worker is replaced and the remaining jobs carry on. Exceptions raised by ``run`` are
failures too (with the traceback's last line), without a restart; a worker whose ``init`` fails
stops the whole run with a ``RuntimeError``.

``init`` and ``run`` must be importable top-level functions (workers start with ``spawn``).
"""

from __future__ import annotations

import multiprocessing as mp
import time
import traceback
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from multiprocessing.connection import Connection, wait
from typing import Any

__all__ = ["JobFailure", "run_jobs"]


@dataclass(frozen=True)
class JobFailure:
    """Why a job produced no result."""

    reason: str


def _worker(conn: Connection, init: Callable[..., Any], init_args: tuple, run: Callable) -> None:
    state = init(*init_args)
    conn.send(("ready", None))
    while True:
        job = conn.recv()
        if job is None:
            return
        try:
            conn.send(("ok", run(state, job)))
        except Exception as err:  # reported to the dispatcher; the worker stays usable
            last = traceback.format_exception_only(type(err), err)[-1].strip()
            conn.send(("error", last))


@dataclass
class _Slot:
    process: Any
    conn: Connection
    ready: bool = False
    job_index: int | None = None
    started: float = 0.0


def run_jobs(
    jobs: Sequence[Any],
    *,
    init: Callable[..., Any],
    init_args: tuple = (),
    run: Callable[[Any, Any], Any],
    num_workers: int,
    timeout_s: float | None = None,
) -> Iterator[tuple[int, Any]]:
    """Run ``run(state, job)`` for every job on ``num_workers`` processes.

    Args:
        jobs: picklable job descriptions.

    Keyword Args:
        init: builds a worker's state from ``init_args`` (once per worker process).
        run: runs one job on that state; its return value must be picklable.
        num_workers: worker processes (at least 1).
        timeout_s: a job running longer is killed and reported as hung (``None``: no limit).

    Yields:
        ``(job index, result or JobFailure)`` in completion order; every job exactly once.
    """
    if num_workers < 1:
        raise ValueError(f"num_workers must be >= 1, got {num_workers}")
    ctx = mp.get_context("spawn")

    def start() -> _Slot:
        parent, child = ctx.Pipe()
        process = ctx.Process(target=_worker, args=(child, init, init_args, run), daemon=True)
        process.start()
        child.close()
        return _Slot(process, parent)

    def stop(slot: _Slot, *, kill: bool) -> None:
        if kill:
            slot.process.kill()
        slot.process.join(timeout=10)
        slot.conn.close()

    todo = list(range(len(jobs)))[::-1]
    slots = [start() for _ in range(min(num_workers, len(jobs)))]
    try:
        while todo or any(s.job_index is not None for s in slots):
            for i, slot in enumerate(slots):
                if slot.ready and slot.job_index is None and todo:
                    try:
                        slot.conn.send(jobs[todo[-1]])
                    except (BrokenPipeError, OSError):  # died while idle: replace it
                        stop(slot, kill=True)
                        slots[i] = start()
                        continue
                    slot.job_index, slot.started = todo.pop(), time.monotonic()
            waiting = [s for s in slots if s.job_index is not None or not s.ready]
            ready = wait(
                [s.conn for s in waiting] + [s.process.sentinel for s in waiting], timeout=1.0
            )
            for i, slot in enumerate(slots):
                if not slot.ready:
                    if slot.conn in ready:
                        try:
                            slot.ready = slot.conn.recv()[0] == "ready"
                        except (EOFError, OSError):
                            pass
                    if not slot.ready and slot.process.sentinel in ready:
                        slot.process.join(timeout=10)
                        raise RuntimeError(
                            f"a worker failed to start (exit code {slot.process.exitcode}): "
                            f"{init.__name__}{init_args!r} raised; see its traceback above"
                        )
                    continue
                if slot.job_index is None:
                    continue
                index = slot.job_index
                if slot.conn in ready:
                    try:
                        status, value = slot.conn.recv()
                    except (EOFError, OSError):
                        status, value = "crash", None
                    if status != "crash":
                        slot.job_index = None
                        yield index, value if status == "ok" else JobFailure(value)
                        continue
                elif slot.process.sentinel not in ready:
                    if timeout_s is None or time.monotonic() - slot.started <= timeout_s:
                        continue
                    stop(slot, kill=True)
                    slots[i] = start()
                    yield index, JobFailure(f"worker hung: killed after {timeout_s:g} s")
                    continue
                slot.process.join(timeout=10)
                code = slot.process.exitcode
                stop(slot, kill=code is None)
                slots[i] = start()
                yield index, JobFailure(f"worker crashed (exit code {code})")
    finally:
        for slot in slots:
            try:
                slot.conn.send(None)
            except (BrokenPipeError, OSError):
                pass
            stop(slot, kill=False)
            if slot.process.is_alive():
                slot.process.kill()
