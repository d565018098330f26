"""Smoke tests of ``python -m dlam.bench pretrain-step`` and ``attention`` on tiny configs."""

from __future__ import annotations

import re

import pytest
import torch

import dlam.precision as precision_module
from dlam.bench.__main__ import main as bench_main

TINY = ["--image-size", "16", "--width", "48", "--depth", "1", "--batch-size", "2"]
TINY += ["--threads", "1", "--peak-size", "256"]


def _lines(capsys: pytest.CaptureFixture[str]) -> list[str]:
    return capsys.readouterr().out.strip().splitlines()


def _value(lines: list[str], name: str) -> float:
    (line,) = [line for line in lines if line.startswith(f"{name}=")]
    return float(line.split("=", 1)[1].split()[0])


@pytest.mark.parametrize("attn", ["math", "sdpa"])
def test_pretrain_step_prints_mfu_last(capsys: pytest.CaptureFixture[str], attn: str) -> None:
    bench_main(["pretrain-step", *TINY, "--steps", "2", "--warmup", "1", "--attn", attn])
    lines = _lines(capsys)
    assert re.fullmatch(r"mfu=\d+\.\d{3}", lines[-1])
    assert _value(lines, "flops_per_step_gflop") > 0
    assert _value(lines, "peak_fp32_matmul_gflops") > 0
    assert _value(lines, "peak_bf16_matmul_gflops") > 0
    assert _value(lines, "triplets_per_s") > 0


@pytest.mark.parametrize(("cpu", "expected"), [("avx2", "fp32"), ("amx", "bf16")])
def test_pretrain_step_runs_in_the_chosen_precision(
    fake_cpu, capsys: pytest.CaptureFixture[str], cpu: str, expected: str
) -> None:
    """``auto`` runs fp32 on an AVX2-only CPU and bf16 with AMX (faked capabilities), and the MFU
    is the achieved rate over the peak of that precision."""
    fake_cpu(cpu)
    bench_main(["pretrain-step", *TINY, "--steps", "1", "--warmup", "0"])
    lines = _lines(capsys)
    (chosen,) = [line for line in lines if line.startswith("precision=")]
    assert chosen.split()[0] == f"precision={expected}"
    achieved = _value(lines, "achieved_gflops")
    peak = _value(lines, f"peak_{expected}_matmul_gflops")
    # both printed rates are rounded to 0.1 GFLOP/s (bf16 without AMX peaks near 1 GFLOP/s, where
    # that rounding alone moves the ratio by ~10 %); the printed MFU has three decimals
    low, high = (
        max(achieved - 0.05, 0.0) / (peak + 0.05),
        (achieved + 0.05) / max(peak - 0.05, 1e-9),
    )
    assert low - 1e-3 <= _value(lines, "mfu") <= high + 1e-3


def test_pretrain_step_forced_bf16_warns_without_native_bf16(
    fake_cpu, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    fake_cpu("avx2")
    monkeypatch.setattr(precision_module, "bf16_slowdown", lambda: 80.0)
    bench_main(["pretrain-step", *TINY, "--steps", "1", "--warmup", "0", "--precision", "bf16"])
    lines = _lines(capsys)
    assert any("80x slower than fp32" in line for line in lines)
    assert [line for line in lines if line.startswith("precision=")][0].startswith("precision=bf16")


def test_pretrain_step_counts_flops() -> None:
    from dlam.bench.pretrain_step import build_step, count_step_flops
    from dlam.modules import ModelConfig

    config = ModelConfig(image_size=16, width=48, encoder_depth=1, decoder_depth=1)
    step, _ = build_step(config, "dlam", batch_size=2)
    assert count_step_flops(step) > 0


def test_attention_prints_ratio_last(capsys: pytest.CaptureFixture[str]) -> None:
    bench_main(["attention", "--batch-size", "1", "--repeats", "1"])
    lines = _lines(capsys)
    assert re.fullmatch(r"ratio=\d+\.\d{3}", lines[-1])
    assert any(line.startswith("encoder:") for line in lines)


def test_pretrain_step_fusion_flag(capsys: pytest.CaptureFixture[str]) -> None:
    """Early fusion stacks the two frames channel-wise (N + K encoder tokens per pair instead of
    2N + K): the counted FLOPs of one step must shrink."""
    flops = {}
    for fusion in ("late", "early"):
        bench_main(["pretrain-step", *TINY, "--steps", "1", "--warmup", "0", "--fusion", fusion])
        lines = _lines(capsys)
        assert lines[0].startswith("cpu=")  # every printout names its CPU first
        assert f"fusion={fusion}" in lines[1]
        flops[fusion] = _value(lines, "flops_per_step_gflop")
    assert flops["early"] < flops["late"]


def test_profile_step_splits_matmul_from_other_time() -> None:
    """A step of only matmuls spends (almost) nothing outside them; an element-wise step spends
    nothing inside them."""
    from dlam.bench.pretrain_step import profile_step

    a = torch.randn(512, 512, dtype=torch.bfloat16)
    matmuls = profile_step(lambda: [a @ a for _ in range(8)])
    assert matmuls.matmul_seconds > 0
    assert matmuls.other_share < 0.2
    x = torch.randn(1 << 20)
    elementwise = profile_step(lambda: [x.exp() for _ in range(8)])
    assert elementwise.matmul_seconds == 0
    assert elementwise.other_share == 1.0


def test_pretrain_step_breakdown_ceiling_bounds_mfu(capsys: pytest.CaptureFixture[str]) -> None:
    bench_main(["pretrain-step", *TINY, "--steps", "1", "--warmup", "1", "--breakdown"])
    lines = _lines(capsys)
    assert 0 < _value(lines, "time_outside_matmuls") < 1
    # The ceiling divides the same FLOPs by only the matmul part of a (profiled) step.
    assert _value(lines, "matmul_only_mfu") > 0
