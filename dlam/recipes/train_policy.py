"""Train a flow-matching policy on an action-labelled dataset, with or without latent streams.

Examples::

    # joint actions + DLAM latent means (labels precomputed by python -m dlam.recipes.label)
    python -m dlam.recipes.train_policy data_path=data/mw
    # the same without labels: the frozen encoder runs on every batch
    python -m dlam.recipes.train_policy data_path=data/mw latent_source=encoder \\
        encoder_checkpoint=runs/pretrain/dlam-seed0
    # the action-only baseline
    python -m dlam.recipes.train_policy data_path=data/mw policy=action_only
    # continue an interrupted run (same overrides; bit-for-bit the same losses on CPU)
    python -m dlam.recipes.train_policy data_path=data/mw resume=true
    # two CPU processes (gloo), global batch 32 split 16 + 16
    torchrun --nproc_per_node 2 -m dlam.recipes.train_policy data_path=data/mw \\
        trainer.num_threads=1

Outputs under ``output_dir``: ``checkpoints/`` (the actor's weights, optimizer state and a
``config.json`` holding the actor config and the encoder checkpoint path and variant; load with
:func:`dlam.training.load_policy`) and ``logs/scalars/train/*.csv``. The loop, its NaN guard,
exact resume and ``torchrun`` data parallelism are :class:`dlam.training.Trainer`'s (the
``trainer`` group; ``trainer.device=cuda`` trains on the GPU).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import hydra
from omegaconf import DictConfig, OmegaConf

from dlam.data import EpisodeDataset
from dlam.modules.flow_actor import FlowMatchingActor
from dlam.objectives.flow_matching import FlowMatchingLoss
from dlam.recipes import CONFIG_PATH
from dlam.training import (
    POLICY_RESUME_MUST_MATCH,
    DistributedContext,
    Trainer,
    TrainerConfig,
    distributed_session,
    fit_normalizer,
    make_actor_config,
    make_latent_source,
    make_optimization,
    make_policy_stream,
    policy_description,
    policy_variant,
    run_directory,
)

__all__ = ["CONFIG_PATH", "main", "run"]


def run(cfg: DictConfig) -> dict[str, Any]:
    """Train from a composed ``train_policy`` config.

    Order: trainer settings and process group → threads and seed → dataset, latent source and
    sampler → actor, its normalisation statistics and loss → optimizer → checkpoints → trainer
    (→ resume) → logger → loop.

    Returns:
        ``{"step", "checkpoint", "metrics"}``: the final step, its checkpoint directory and the
        last logged metrics.
    """
    config = OmegaConf.to_container(cfg, resolve=True)
    settings = TrainerConfig.from_dict(config["trainer"])
    with distributed_session(settings.device) as context:
        summary = _train(config, settings, context).train()
    return {"step": summary.step, "checkpoint": summary.checkpoint, "metrics": summary.metrics}


def _train(config: dict[str, Any], settings: TrainerConfig, context: DistributedContext) -> Trainer:
    """The started (resumed or fresh) trainer of the run, its logger attached."""
    settings.configure_process()
    policy = config["policy"]
    dataset = EpisodeDataset.load(config["data_path"])
    views = list(config["views"] or dataset.cameras)
    latents = make_latent_source(config, dataset, views) if policy["latent_streams"] else None
    stream = make_policy_stream(
        config,
        dataset,
        views,
        latents,
        batch_size=settings.batch_size,
        seed=settings.seed,
        rank=context.rank,
        world_size=context.world_size,
        device=context.device,
    )
    latent_shape = latents.latent_shape if latents is not None else None
    actor_config = make_actor_config(policy, stream.sampler, latent_shape, dataset.resolution[0])
    actor = FlowMatchingActor(actor_config).to(context.device)
    normalization = fit_normalizer(actor, stream, latents)
    loss = FlowMatchingLoss(actor, **policy["loss"])
    optimizer, scheduler = make_optimization(actor, config["optim"], total_steps=settings.steps)

    output_dir = Path(config["output_dir"])
    encoder = latents.encoder if latents is not None else None
    trainer = Trainer(
        loss,
        optimizer,
        scheduler,
        stream,
        config=settings,
        context=context,
        variant=policy_variant(policy["name"], encoder),
        model=actor,
        description=policy_description(
            actor_config,
            encoder=encoder,
            replan_every=policy["replan_every"],
            config=config,
            normalization=normalization,
            render=dataset.metadata.get("render"),
            data={"path": str(dataset.path), "sha256": dataset.content_digest()},
        ),
        resume_must_match=POLICY_RESUME_MUST_MATCH,
        name="train_policy",
        **run_directory(output_dir, config["logger"], keep_checkpoints=settings.keep_checkpoints),
    )
    trainer.start(resume=config["resume"])
    trainer.start_logger(config["logger"], log_dir=output_dir, config=config)
    return trainer


@hydra.main(config_path=CONFIG_PATH, config_name="train_policy", version_base=None)
def main(cfg: DictConfig) -> None:
    """Entry point of ``python -m dlam.recipes.train_policy``."""
    summary = run(cfg)
    print(f"policy checkpoint: {summary['checkpoint']}")


if __name__ == "__main__":
    main()
