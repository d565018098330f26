"""Builders and constants shared by the policy tests."""

from __future__ import annotations

from pathlib import Path

import torch

from dlam.data import EpisodeDataset, EpisodeDatasetWriter
from dlam.envs import metaworld_instruction
from dlam.modules import FlowActorConfig, ModelConfig
from dlam.training import CheckpointManager, checkpoint_description, make_loss

#: Two views at 16 px (the tiny encoder's size).
VIEWS = ("corner2", "gripperPOV")
RES = 16
ACTION_DIM = 4
STATE_DIM = 4
#: Episode lengths and tasks of the tiny dataset.
LENGTHS = (6, 9, 4)
TASKS = ("reach", "push", "reach")


def tiny_model_config() -> ModelConfig:
    return ModelConfig(
        image_size=RES, patch_size=8, width=32, encoder_depth=1, decoder_depth=1,
        num_heads=2, num_latents=2, latent_dim=4,
    )


def actor_config(**overrides) -> FlowActorConfig:
    base = dict(
        action_dim=ACTION_DIM, horizon=3, views=VIEWS, image_size=RES,
        instructions=tuple(map(metaworld_instruction, ("reach", "push"))), latent_views=VIEWS,
        num_latents=2, latent_dim=4, state_dim=STATE_DIM, width=32, depth=1, num_heads=2,
        num_steps=4,
    )
    base.update(overrides)
    return FlowActorConfig(**base)


def write_tiny_dataset(path: Path) -> EpisodeDataset:
    """Three episodes (lengths 6, 9, 4) of random frames, actions and states; two views."""
    g = torch.Generator().manual_seed(0)
    with EpisodeDatasetWriter(
        path, cameras=list(VIEWS), resolution=RES, fps=10, heldout_fraction=0.0
    ) as writer:
        for length, task in zip(LENGTHS, TASKS, strict=True):
            frames = {
                v: torch.randint(0, 256, (length, 3, RES, RES), generator=g, dtype=torch.uint8)
                for v in VIEWS
            }
            writer.add_episode(
                frames,
                task=task,
                actions=torch.rand(length, ACTION_DIM, generator=g) * 2 - 1,
                states=torch.randn(length, STATE_DIM, generator=g),
                instruction=metaworld_instruction(task),
            )
    return EpisodeDataset.load(path)


def save_pretrained(root: Path, variant: str = "dlam") -> Path:
    """A randomly initialised tiny model saved as a pretraining checkpoint; returns its dir."""
    config = tiny_model_config()
    loss = make_loss(config, variant)
    return CheckpointManager(root / "checkpoints").save(
        1,
        model=loss,
        trainer_state={},
        config=checkpoint_description(
            variant=variant, model_config=config, loss_options={}, config={}
        ),
        variant=variant,
    )
