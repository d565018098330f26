"""Top-level job functions for the worker-pool tests (spawned workers import them by name)."""

from __future__ import annotations

import os
import time


def init_offset(offset: int) -> dict[str, int]:
    return {"offset": offset, "pid": os.getpid()}


def run_job(state: dict[str, int], job: tuple[str, int]) -> tuple[int, int]:
    kind, value = job
    if kind == "raise":
        raise ValueError(f"bad job {value}")
    if kind == "crash":
        os._exit(3)
    if kind == "hang":
        time.sleep(60)
    return value + state["offset"], state["pid"]


def init_fail() -> None:
    raise RuntimeError("cannot load the policy")
