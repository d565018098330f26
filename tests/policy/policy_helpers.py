"""Builders and constants shared by the policy tests."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import torch
from hydra import compose, initialize_config_dir
from omegaconf import DictConfig
from tiny_model import TINY_MODEL_SIZES

from dlam.data import EpisodeDataset, EpisodeDatasetWriter
from dlam.data.policy_dataset import LatentLabels
from dlam.envs import metaworld_instruction
from dlam.modules import FlowActorConfig, ModelConfig
from dlam.recipes import CONFIG_DIR
from dlam.recipes.label import label_dataset
from dlam.training import CheckpointManager, checkpoint_description, make_loss

#: Two views at 16 px (the tiny encoder's size).
VIEWS = ("corner2", "gripperPOV")
RES = TINY_MODEL_SIZES["image_size"]
ACTION_DIM = 4
STATE_DIM = 4
#: Episode lengths and tasks of the tiny dataset.
LENGTHS = (6, 9, 4)
TASKS = ("reach", "push", "reach")
#: Overrides of a tiny, 4-step policy training run.
TINY = [
    "policy.width=32",
    "policy.depth=1",
    "policy.num_heads=2",
    "policy.horizon=3",
    "policy.replan_every=3",
    "policy.num_steps=3",
    "trainer.steps=4",
    "trainer.batch_size=4",
    "trainer.log_every=2",
    "trainer.checkpoint_every=2",
    "trainer.num_threads=1",
    "trainer.precision=fp32",
    "trainer.progress=false",
    "optim.warmup_steps=1",
    "optim.lr=1e-3",
]


def compose_train(data: Path, out: Path, *overrides: str) -> DictConfig:
    """The ``train_policy`` config of a :data:`TINY` run on ``data`` into ``out``."""
    with initialize_config_dir(config_dir=CONFIG_DIR, version_base=None):
        return compose(
            "train_policy", overrides=[*TINY, f"data_path={data}", f"output_dir={out}", *overrides]
        )


def write_labels(pretrained: Path, dataset: EpisodeDataset, **options) -> LatentLabels:
    """:func:`~dlam.recipes.label.label_dataset` in fp32 without a progress bar; no
    informativeness measurement unless ``informativeness_pairs`` is given."""
    options = {"informativeness_pairs": 0, **options}
    return label_dataset(pretrained, dataset.path, precision="fp32", progress=False, **options)


def tiny_model_config() -> ModelConfig:
    return ModelConfig(**TINY_MODEL_SIZES)


def actor_config(**overrides) -> FlowActorConfig:
    base = dict(
        action_dim=ACTION_DIM,
        horizon=3,
        views=VIEWS,
        image_size=RES,
        instructions=tuple(map(metaworld_instruction, ("reach", "push"))),
        latent_views=VIEWS,
        num_latents=2,
        latent_dim=4,
        state_dim=STATE_DIM,
        width=32,
        depth=1,
        num_heads=2,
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


def save_pretrained(
    root: Path, variant: str = "dlam", *, step: int = 1, run_config: dict | None = None
) -> Path:
    """A randomly initialised tiny model saved as a pretraining checkpoint at ``step`` of a run
    whose config is ``run_config`` (default: empty); returns its dir."""
    config = tiny_model_config()
    loss = make_loss(config, variant)
    return CheckpointManager(root / "checkpoints").save(
        step,
        model=loss,
        trainer_state={},
        config=checkpoint_description(
            variant=variant, model_config=config, loss_options={}, config=run_config or {}
        ),
        variant=variant,
    )


#: The LIBERO cameras, actions and state of :func:`write_libero_dataset`.
LIBERO_VIEWS = ("agentview", "robot0_eye_in_hand")
LIBERO_ACTION_DIM, LIBERO_STATE_DIM = 7, 8


def write_libero_dataset(path: Path, instructions: Sequence[str]) -> EpisodeDataset:
    """One 5-frame episode per instruction of random frames (both LIBERO cameras, 16 px), 7-dim
    actions and 8-dim states: enough to train a tiny policy that LIBERO evaluation accepts."""
    g = torch.Generator().manual_seed(0)
    with EpisodeDatasetWriter(
        path, cameras=list(LIBERO_VIEWS), resolution=RES, fps=20, heldout_fraction=0.0
    ) as writer:
        for i, instruction in enumerate(instructions):
            frames = {
                v: torch.randint(0, 256, (5, 3, RES, RES), generator=g, dtype=torch.uint8)
                for v in LIBERO_VIEWS
            }
            writer.add_episode(
                frames,
                task=f"task{i}",
                actions=torch.rand(5, LIBERO_ACTION_DIM, generator=g) * 2 - 1,
                states=torch.randn(5, LIBERO_STATE_DIM, generator=g),
                instruction=instruction,
            )
    return EpisodeDataset.load(path)
