"""``precision: auto`` picks bf16 only where the hardware multiplies it natively (faked CPUs)."""

from __future__ import annotations

import logging

import pytest
import torch

import dlam.precision as precision_module
from dlam.precision import PRECISIONS, bf16_slowdown, bf16_support, resolve_precision


@pytest.mark.parametrize(
    ("cpu", "expected"),
    [("avx2", "fp32"), ("avx512", "fp32"), ("avx512_bf16", "bf16"), ("amx", "bf16")],
)
def test_auto_follows_native_bf16(fake_cpu, cpu: str, expected: str) -> None:
    fake_cpu(cpu)
    precision = resolve_precision("auto", "cpu", announce=False)
    assert precision.name == expected
    assert precision.bf16 is (expected == "bf16")
    assert precision.describe()["requested"] == "auto"
    assert "CPU capability AVX" in precision.reason


def test_reason_names_the_missing_features(fake_cpu) -> None:
    fake_cpu("avx2")
    support = bf16_support("cpu")
    assert not support.native
    assert support.reason == "CPU capability AVX2, no AMX, no AVX512-BF16"
    fake_cpu("amx")
    assert bf16_support("cpu").reason == "CPU capability AVX512, AMX, AVX512-BF16"


def test_autocast_context_matches_the_choice(fake_cpu) -> None:
    x = torch.randn(4, 8)
    w = torch.randn(8, 3)
    fake_cpu("avx2")
    with resolve_precision("auto", "cpu", announce=False).autocast():
        assert (x @ w).dtype == torch.float32
    fake_cpu("amx")
    with resolve_precision("auto", "cpu", announce=False).autocast():
        assert (x @ w).dtype == torch.bfloat16
    with resolve_precision("fp32", "cpu", announce=False).autocast():
        assert (x @ w).dtype == torch.float32


def test_explicit_bf16_without_native_support_warns_with_the_slowdown(
    fake_cpu, monkeypatch: pytest.MonkeyPatch
) -> None:
    fake_cpu("avx2")
    monkeypatch.setattr(precision_module, "bf16_slowdown", lambda: 87.0)
    with pytest.warns(RuntimeWarning, match="bf16 matmul measured 87x slower than fp32"):
        precision = resolve_precision("bf16", "cpu")
    assert precision.name == "bf16" and precision.requested == "bf16"


def test_explicit_bf16_with_native_support_is_silent(fake_cpu, recwarn) -> None:
    fake_cpu("amx")
    assert resolve_precision("bf16", "cpu").name == "bf16"
    assert not [w for w in recwarn if issubclass(w.category, RuntimeWarning)]


def test_choice_is_logged_once(fake_cpu, caplog: pytest.LogCaptureFixture) -> None:
    fake_cpu("avx2")
    with caplog.at_level(logging.INFO, logger="dlam.precision"):
        resolve_precision("auto", "cpu")
        resolve_precision("auto", "cpu", announce=False)
    (record,) = caplog.records
    assert record.getMessage().startswith("precision=fp32 (requested auto: bf16 not native")


def test_unknown_setting_lists_the_choices() -> None:
    with pytest.raises(ValueError, match=r"precision='fp16'; expected one of \('auto', 'bf16'"):
        resolve_precision("fp16")
    assert PRECISIONS == ("auto", "bf16", "fp32")


@pytest.mark.parametrize(("native", "expected"), [(True, "bf16"), (False, "fp32")])
def test_cuda_follows_native_bf16(monkeypatch: pytest.MonkeyPatch, native: bool, expected: str):
    monkeypatch.setattr(torch.cuda, "current_device", lambda: 0)
    monkeypatch.setattr(torch.cuda, "get_device_name", lambda index: "Fake GPU")
    monkeypatch.setattr(
        torch.cuda, "get_device_capability", lambda index: (8, 0) if native else (7, 5)
    )
    monkeypatch.setattr(torch.cuda, "is_bf16_supported", lambda including_emulation=True: native)
    precision = resolve_precision("auto", "cuda", announce=False)
    assert precision.name == expected and precision.device_type == "cuda"
    assert "Fake GPU (compute capability" in precision.reason


def test_slowdown_probe_measures_this_cpu() -> None:
    threads = torch.get_num_threads()
    ratio = bf16_slowdown(size=256, repeats=5)
    assert torch.get_num_threads() == threads  # the probe's one thread is undone
    features = precision_module.cpu_features()
    if bf16_support("cpu").native:
        assert ratio < 3.0, ratio  # native bf16 is not much slower than fp32
    elif features["capability"] == "AVX2":
        assert ratio > 2.0, ratio  # emulated: measured 51-80x at 256 on an AVX2 EPYC
