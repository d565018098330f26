"""Smoke test of ``python -m dlam.bench policy`` on a tiny actor."""

from __future__ import annotations

import pytest

from dlam.bench.__main__ import main as bench_main


def test_policy_bench_prints_latency(capsys: pytest.CaptureFixture[str]) -> None:
    bench_main(["policy", "--image-size", "16", "--width", "32", "--depth", "1", "--heads", "2",
                "--num-steps", "2", "--repeats", "1", "--threads", "1", "--views", "corner2"])
    lines = capsys.readouterr().out.strip().splitlines()
    assert lines[-1].startswith("chunk_latency_ms=")
    assert float(lines[-1].split("=", 1)[1]) > 0
    assert any(line.startswith("fp32_chunk_latency_ms=") for line in lines)
