"""A run's own provenance across launches (record_launch) and one provenance for several runs
(merge_made)."""

from __future__ import annotations

import json

import pytest

from dlam.experiments import run_info
from dlam.experiments.run_info import MixedPrecision, merge_made, record_launch, run_made

FP32_AVX2 = {"requested": "auto", "precision": "fp32", "device": "cpu", "reason": "AVX2"}
FP32_AVX512 = {"requested": "auto", "precision": "fp32", "device": "cpu", "reason": "AVX512"}
BF16_AMX = {"requested": "auto", "precision": "bf16", "device": "cpu", "reason": "AMX"}


def launch(monkeypatch, directory, **facts) -> dict:
    """Record a launch on a machine whose collect_run_info gives ``facts``; the record read back."""
    base = {"started": "t", "commit": "c", "dirty": False, "hardware": "h", "threads": 1}
    info = {**base, "torch": "2.13.0+cpu", "precision": FP32_AVX2, "settings": {}, **facts}
    monkeypatch.setattr(run_info, "collect_run_info", lambda settings, env=None: dict(info))
    record_launch(directory, {})
    return json.loads((directory / "run_info.json").read_text())


def test_a_resumed_run_lists_every_launchs_commit_threads_and_machine(tmp_path, monkeypatch):
    first = dict(started="t0", commit="aaaaaa1", hardware="AMD EPYC, 2 cores", threads=2)
    launch(monkeypatch, tmp_path, **first)
    second = dict(started="t1", commit="bbbbbb2", hardware="Intel Xeon, 2 cores", dirty=True)
    launch(monkeypatch, tmp_path, **second, precision=FP32_AVX512)
    made = launch(monkeypatch, tmp_path, started="t2", commit="bbbbbb2", threads=2)
    assert made["started"] == "t0" and made["dirty"] is True
    assert made["commit"] == "aaaaaa1, bbbbbb2"
    assert made["threads"] == "1, 2"  # ascending, each count once
    assert made["hardware"] == "AMD EPYC, 2 cores; Intel Xeon, 2 cores; h"
    assert made["precision"] == FP32_AVX2  # fp32 throughout: the reasons may differ
    assert merge_made([run_made(tmp_path)])["threads"] == "1, 2"


def test_a_run_resumed_in_another_precision_is_refused_when_merged(tmp_path, monkeypatch):
    launch(monkeypatch, tmp_path)
    made = launch(monkeypatch, tmp_path, precision=BF16_AMX)
    assert made["precision"] == [FP32_AVX2, BF16_AMX]
    assert launch(monkeypatch, tmp_path)["precision"] == [FP32_AVX2, BF16_AMX]  # kept
    with pytest.raises(MixedPrecision, match=r"\['bf16', 'fp32'\]"):
        merge_made([run_made(tmp_path)])


def test_merge_made_takes_the_earliest_start_and_every_commit():
    runs = [
        {"commit": "b", "started": "2026-01-02", "threads": 1, "precision": FP32_AVX2},
        {"commit": "a, b", "started": "2026-01-01", "threads": "2", "precision": FP32_AVX512},
    ]
    merged = merge_made(runs)
    assert (merged["commit"], merged["started"], merged["threads"]) == (
        "b, a",
        "2026-01-01",
        "1, 2",
    )
    with pytest.raises(MixedPrecision):
        merge_made([runs[0], {"commit": "c", "precision": BF16_AMX}])
    with pytest.raises(ValueError, match="no provenance"):
        merge_made([])
