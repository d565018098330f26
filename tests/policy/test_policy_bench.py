"""Smoke test of ``python -m dlam.bench policy`` on a tiny actor."""

from __future__ import annotations

import pytest

from dlam.bench.__main__ import main as bench_main

TINY = [
    "policy",
    "--image-size",
    "16",
    "--width",
    "32",
    "--depth",
    "1",
    "--heads",
    "2",
    "--num-steps",
    "2",
    "--repeats",
    "1",
    "--threads",
    "1",
    "--views",
    "corner2",
]


def _values(capsys: pytest.CaptureFixture[str]) -> tuple[list[str], dict[str, float]]:
    lines = capsys.readouterr().out.strip().splitlines()
    values = {}
    for line in lines:
        name, _, value = line.partition("=")
        if name.endswith(("_ms", "_s")):
            values[name] = float(value)
    return lines, values


def test_policy_bench_times_bf16_only_where_native(
    fake_cpu, capsys: pytest.CaptureFixture[str]
) -> None:
    fake_cpu("avx2")
    bench_main([*TINY, "--no-compile"])
    lines, values = _values(capsys)
    assert lines[-1].startswith("chunk_latency_ms=")
    assert values["chunk_latency_ms"] == values["eager_fp32_chunk_latency_ms"] > 0
    assert "eager_bf16_chunk_latency_ms" not in values
    assert any(line.startswith("bf16 not timed: not native") for line in lines)
    assert not any(name.startswith("compiled") for name in values)


def test_policy_bench_times_both_with_native_bf16(
    fake_cpu, capsys: pytest.CaptureFixture[str]
) -> None:
    fake_cpu("amx")
    bench_main([*TINY, "--no-compile"])
    lines, values = _values(capsys)
    assert values["chunk_latency_ms"] == values["eager_bf16_chunk_latency_ms"] > 0
    assert values["eager_fp32_chunk_latency_ms"] > 0
    assert "precision=bf16" in " ".join(lines)


@pytest.mark.slow  # compiles the actor twice (tens of seconds)
def test_policy_bench_times_the_compiled_actor(capsys: pytest.CaptureFixture[str]) -> None:
    bench_main([*TINY, "--precision", "fp32"])
    lines, values = _values(capsys)
    assert values["chunk_latency_ms"] == values["compiled_fp32_chunk_latency_ms"] > 0
    assert values["compile_s"] > 0
