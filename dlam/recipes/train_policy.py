"""Train a flow-matching policy on an action-labelled dataset, with or without latent streams.

Examples::

    # joint actions + DLAM latent means (labels precomputed by python -m dlam.recipes.label)
    python -m dlam.recipes.train_policy data_path=data/mw
    # the same without labels: the frozen encoder runs on every batch
    python -m dlam.recipes.train_policy data_path=data/mw latent_source=encoder \\
        encoder_checkpoint=runs/pretrain/dlam-seed0
    # the action-only baseline
    python -m dlam.recipes.train_policy data_path=data/mw policy=action_only
    # continue an interrupted run
    python -m dlam.recipes.train_policy data_path=data/mw resume=true

Outputs under ``output_dir``: ``checkpoints/`` (the actor's weights, optimizer state and a
``config.json`` holding the actor config and the encoder checkpoint path and variant; load with
(:func:`dlam.training.load_policy`) and ``logs/scalars/train/*.csv``.
"""

from __future__ import annotations

import logging
import time
from pathlib import Path
from typing import Any

import hydra
import torch
from omegaconf import DictConfig, OmegaConf
from tqdm.auto import tqdm

from dlam.data import EpisodeDataset
from dlam.data.policy_dataset import LatentLabels, PolicyChunkSampler, default_labels_path
from dlam.envs.latent_target import LatentTargetTransform
from dlam.modules.flow_actor import FlowActorConfig, FlowMatchingActor
from dlam.objectives import check_finite_losses
from dlam.objectives.flow_matching import FlowMatchingLoss
from dlam.precision import resolve_precision
from dlam.recipes import CONFIG_PATH
from dlam.training import (
    POLICY_KIND,
    CheckpointManager,
    MetricMeter,
    load_pretrained,
    load_trainer_state,
    load_weights,
    make_logger,
    make_optimization,
    truncate_csv_scalars,
)
from dlam.training.checkpoint import capture_rng_state, restore_rng_state

__all__ = ["CONFIG_PATH", "main", "run"]

LATENT_SOURCES = ("labels", "encoder")

logger = logging.getLogger(__name__)


def _latent_source(
    config: dict[str, Any], dataset: EpisodeDataset, views: list[str]
) -> tuple[LatentLabels | None, LatentTargetTransform | None, dict[str, Any], tuple[int, int]]:
    """``(labels, transform, encoder description, (K, d))`` of a joint policy."""
    source = config["latent_source"]
    if source not in LATENT_SOURCES:
        raise ValueError(f"latent_source={source!r}; expected one of {LATENT_SOURCES}")
    if source == "labels":
        path = config["labels_path"] or default_labels_path(dataset.path)
        labels = LatentLabels.load(path)
        return labels, None, dict(labels.meta["encoder"]), labels.latent_shape
    if not config["encoder_checkpoint"]:
        raise ValueError("latent_source=encoder needs encoder_checkpoint=<pretraining checkpoint>")
    pretrained = load_pretrained(config["encoder_checkpoint"])
    transform = LatentTargetTransform(pretrained.encoder, views, config["policy"]["horizon"])
    encoder = {"path": str(pretrained.path), "variant": pretrained.variant, "step": pretrained.step}
    shape = (pretrained.model_config.num_latents, pretrained.model_config.latent_dim)
    return None, transform, encoder, shape


def _actor_config(
    policy: dict[str, Any],
    sampler: PolicyChunkSampler,
    latent_shape: tuple[int, int] | None,
    image_size: int,
) -> FlowActorConfig:
    joint = latent_shape is not None
    return FlowActorConfig(
        action_dim=sampler.action_dim,
        horizon=policy["horizon"],
        views=sampler.views,
        image_size=image_size,
        instructions=sampler.instructions,
        latent_views=sampler.views if joint else (),
        num_latents=latent_shape[0] if joint else 0,
        latent_dim=latent_shape[1] if joint else 0,
        state_dim=sampler.state_dim if policy["use_state"] else None,
        width=policy["width"],
        depth=policy["depth"],
        num_heads=policy["num_heads"],
        mlp_ratio=policy["mlp_ratio"],
        image_encoder=policy["image_encoder"],
        patch_size=policy["patch_size"],
        latent_tokens=policy["latent_tokens"],
        attention=policy["attention"],
        num_steps=policy["num_steps"],
        action_clip=policy["action_clip"],
    )


def run(cfg: DictConfig) -> dict[str, Any]:
    """Train from a composed ``train_policy`` config.

    Order: threads and seed → dataset, latent source and sampler → actor and loss → optimizer →
    checkpoints (→ resume) → logger → loop.

    Returns:
        ``{"step", "checkpoint", "metrics"}``: the final step, its checkpoint directory and the
        last logged metrics.
    """
    config = OmegaConf.to_container(cfg, resolve=True)
    trainer, policy = config["trainer"], config["policy"]
    if trainer["num_threads"]:
        torch.set_num_threads(trainer["num_threads"])
    torch.manual_seed(trainer["seed"])

    dataset = EpisodeDataset.load(config["data_path"])
    views = list(config["views"] or dataset.cameras)
    labels = transform = encoder = latent_shape = None
    if policy["latent_streams"]:
        labels, transform, encoder, latent_shape = _latent_source(config, dataset, views)
    sampler = PolicyChunkSampler(
        dataset,
        horizon=policy["horizon"],
        views=views,
        split=config["split"],
        labels=labels,
        latent_views=views if labels is not None else (),
        frame_windows=transform is not None,
        use_state=policy["use_state"],
        seed=trainer["seed"],
    )
    actor_config = _actor_config(policy, sampler, latent_shape, dataset.resolution[0])
    actor = FlowMatchingActor(actor_config)
    loss = FlowMatchingLoss(actor, **policy["loss"])
    optimizer, scheduler = make_optimization(actor, config["optim"], total_steps=trainer["steps"])

    output_dir = Path(config["output_dir"])
    checkpoints = CheckpointManager(output_dir / "checkpoints", keep=trainer["keep_checkpoints"])
    meter = MetricMeter()
    start = 0
    latest = checkpoints.latest()
    if latest is not None:
        if not config["resume"]:
            raise FileExistsError(
                f"{output_dir} already holds a run (latest checkpoint {latest.name}); pass "
                "resume=true to continue it, or choose another output_dir"
            )
        start = load_weights(actor, latest)
        state = load_trainer_state(latest)
        optimizer.load_state_dict(state["optimizer"])
        scheduler.load_state_dict(state["scheduler"])
        sampler.load_state_dict(state["sampler"])
        meter.load_state_dict(state["meter"])
        restore_rng_state(state["rng"])
        if config["logger"].get("backend") == "csv":
            truncate_csv_scalars(output_dir, config["logger"].get("exp_name", "logs"), start)
    precision = resolve_precision(trainer["precision"], "cpu")
    description = {
        "kind": POLICY_KIND,
        "precision": precision.describe(),
        "actor_config": actor_config.to_dict(),
        "encoder": encoder,
        "replan_every": policy["replan_every"],
        "config": config,
    }
    variant = f"policy/{policy['name']}" + (f"/{encoder['variant']}" if encoder else "")
    log = make_logger(**config["logger"], log_dir=output_dir, config=config)

    def save(step: int) -> Path:
        return checkpoints.save(
            step,
            model=actor,
            trainer_state={
                "optimizer": optimizer.state_dict(),
                "scheduler": scheduler.state_dict(),
                "sampler": sampler.state_dict(),
                "meter": meter.state_dict(),
                "rng": capture_rng_state(),
            },
            config=description,
            variant=variant,
        )

    actor.train()
    metrics: dict[str, float] = {}
    path = latest
    bar = tqdm(
        total=trainer["steps"],
        initial=start,
        disable=not trainer["progress"],
        desc="train_policy",
        unit="step",
    )
    tick = time.perf_counter()
    for step in range(start + 1, trainer["steps"] + 1):
        batch = sampler.sample(trainer["batch_size"])
        if transform is not None:
            batch = transform(batch)
        with precision.autocast():
            losses = loss(batch)
        total = sum(v for k, v in losses.items() if k.startswith("loss_"))
        optimizer.zero_grad(set_to_none=True)
        total.backward()
        if trainer["grad_clip"]:
            torch.nn.utils.clip_grad_norm_(actor.parameters(), trainer["grad_clip"])
        optimizer.step()
        scheduler.step()
        meter.update(losses)
        if step % trainer["log_every"] == 0 or step == trainer["steps"]:
            check_finite_losses(losses, step=step)
            metrics = {f"train/{k}": v for k, v in meter.compute().items()}
            metrics["train/lr"] = scheduler.get_last_lr()[0]
            metrics["perf/steps_per_s"] = meter.count / max(time.perf_counter() - tick, 1e-9)
            meter.reset()
            tick = time.perf_counter()
            if log is not None:
                for name, value in metrics.items():
                    log.log_scalar(name, value, step=step)
            bar.set_postfix(loss=f"{sum(v for k, v in metrics.items() if '/loss_' in k):.4f}")
        if step % trainer["checkpoint_every"] == 0 or step == trainer["steps"]:
            path = save(step)
        bar.update()
    bar.close()
    return {"step": trainer["steps"], "checkpoint": path, "metrics": metrics}


@hydra.main(config_path=CONFIG_PATH, config_name="train_policy", version_base=None)
def main(cfg: DictConfig) -> None:
    """Entry point of ``python -m dlam.recipes.train_policy``."""
    summary = run(cfg)
    print(f"policy checkpoint: {summary['checkpoint']}")


if __name__ == "__main__":
    main()
