"""Shared fixtures: tiny model sizes that keep the suite fast on 2 cores."""

from __future__ import annotations

import os

import pytest
import torch

os.environ.setdefault("MUJOCO_GL", "osmesa")
os.environ.setdefault("PYOPENGL_PLATFORM", "osmesa")

from dlam.modules import ModelConfig  # noqa: E402


@pytest.fixture(autouse=True)
def _seed() -> None:
    torch.manual_seed(0)


@pytest.fixture
def tiny_config() -> ModelConfig:
    return ModelConfig(
        image_size=16,
        patch_size=8,
        width=32,
        encoder_depth=1,
        decoder_depth=1,
        num_heads=2,
        num_latents=2,
        latent_dim=4,
    )
