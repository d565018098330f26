"""Shared fixtures: tiny model sizes that keep the suite fast on 2 cores."""

from __future__ import annotations

import importlib.util
import os

import pytest
import torch

os.environ.setdefault("MUJOCO_GL", "osmesa")
os.environ.setdefault("PYOPENGL_PLATFORM", "osmesa")

from tiny_model import TINY_MODEL_SIZES  # noqa: E402

from dlam.envs.libero_config import check_libero_setup  # noqa: E402
from dlam.modules import ModelConfig  # noqa: E402


@pytest.fixture(autouse=True)
def _seed() -> None:
    torch.manual_seed(0)


#: What torch reports on the kinds of CPU this project meets (``fake_cpu`` fixture).
FAKE_CPUS = {
    "avx2": {"capability": "AVX2", "amx": False, "avx512_bf16": False},
    "avx512": {"capability": "AVX512", "amx": False, "avx512_bf16": False},
    "avx512_bf16": {"capability": "AVX512", "amx": False, "avx512_bf16": True},
    "amx": {"capability": "AVX512", "amx": True, "avx512_bf16": True},
}


@pytest.fixture
def fake_cpu(monkeypatch: pytest.MonkeyPatch):
    """``fake_cpu(kind)`` makes :mod:`dlam.precision` see a CPU of :data:`FAKE_CPUS`."""
    import dlam.precision

    def fake(kind: str) -> None:
        monkeypatch.setattr(dlam.precision, "cpu_features", lambda: dict(FAKE_CPUS[kind]))

    return fake


@pytest.fixture
def one_thread():
    """Torch on one thread for the test (the 2 shared cores are contended: two spinning OpenMP
    threads run several times slower than one)."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


@pytest.fixture
def tiny_config() -> ModelConfig:
    return ModelConfig(**TINY_MODEL_SIZES)


@pytest.fixture(scope="session")
def libero_extra() -> None:
    """Skips the requesting test unless the ``libero`` extra is installed and set up."""
    for name in ("robosuite", "bddl", "libero"):
        if importlib.util.find_spec(name) is None:
            pytest.skip("the libero extra is not installed")
    problems = check_libero_setup()
    if problems:
        pytest.skip(f"LIBERO not set up ({'; '.join(problems)}); run dlam.envs.libero_setup")
