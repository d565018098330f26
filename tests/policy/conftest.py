"""Fixtures of the policy tests: one CPU thread, a tiny dataset, a tiny pretrained encoder."""

from __future__ import annotations

from pathlib import Path

import pytest
from policy_helpers import save_pretrained, write_tiny_dataset

from dlam.data import EpisodeDataset


@pytest.fixture(autouse=True)
def _one_thread(one_thread) -> None:
    """Every policy test on one thread (``one_thread`` of tests/conftest.py)."""


@pytest.fixture
def tiny_dataset(tmp_path: Path) -> EpisodeDataset:
    return write_tiny_dataset(tmp_path / "data")


@pytest.fixture
def pretrained_path(tmp_path: Path) -> Path:
    return save_pretrained(tmp_path / "pretrain")
