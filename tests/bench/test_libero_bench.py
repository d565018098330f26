"""Smoke test of ``python -m dlam.bench libero-env`` (needs the ``libero`` extra; ~30 s)."""

from __future__ import annotations

import re

import pytest

from dlam.bench.__main__ import SUBCOMMANDS
from dlam.bench.__main__ import main as bench_main

pytestmark = pytest.mark.mujoco


def test_registered() -> None:
    assert SUBCOMMANDS["libero-env"] == "dlam.bench.libero_env"


def test_libero_env_bench_prints_ratios(
    capsys: pytest.CaptureFixture[str], libero_extra: None
) -> None:
    bench_main(["libero-env", "--resolution", "32", "--steps", "2", "--chunk", "1"])
    lines = capsys.readouterr().out.strip().splitlines()
    assert re.fullmatch(r"ratio=\d+\.\d\d", lines[-1])
    assert any(line.startswith("fast / default: raw ") for line in lines)
    assert any(line.startswith("ours / raw: default ") for line in lines)
