"""Pretrain a latent-action model (DLAM or a baseline variant) on triplets of action-free video.

Examples::

    # DLAM on procedural sprite video, CPU model (bf16 autocast), into runs/pretrain/dlam-seed0
    python -m dlam.recipes.pretrain
    # a baseline on a collected MetaWorld dataset, shorter run, TensorBoard logs
    python -m dlam.recipes.pretrain model=alam data=metaworld data.path=data/metaworld_mt50 \\
        trainer.steps=5000 logger=tensorboard
    # continue an interrupted run (same overrides; bit-for-bit the same losses on CPU)
    python -m dlam.recipes.pretrain model=alam data=metaworld trainer.steps=5000 resume=true
    # two CPU processes (gloo), global batch 32 split 16 + 16
    torchrun --nproc_per_node 2 -m dlam.recipes.pretrain trainer.num_threads=1
    # the paper-sized model on a GPU
    python -m dlam.recipes.pretrain model_size=paper trainer.device=cuda trainer.batch_size=128

Outputs under ``output_dir``: ``checkpoints/`` (see :mod:`dlam.training.checkpoint`; load one with
:func:`dlam.training.load_pretrained`), ``logs/scalars/train/*.csv``, the watch's
``logs/scalars/watch/*.csv`` and ``logs/images/watch/reconstruction/step_*.png`` (every
``trainer.eval_every`` steps, :mod:`dlam.training.watch`) and hydra's ``.hydra/``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import hydra
from omegaconf import DictConfig, OmegaConf

from dlam.configs.presets import with_preset
from dlam.recipes import CONFIG_PATH
from dlam.training import (
    DistributedContext,
    PretrainTrainer,
    TrainerConfig,
    TrainSummary,
    checkpoint_description,
    distributed_session,
    make_loss,
    make_model_config,
    make_optimization,
    make_triplet_source,
    run_directory,
    split_model_group,
)
from dlam.training.watch import make_latent_watch

__all__ = ["CONFIG_PATH", "main", "run"]


def run(cfg: DictConfig) -> TrainSummary:
    """Build every part from the composed config, in a fixed order, and train.

    Order: trainer settings and process group → threads and seed → model and loss → data stream
    → optimizer and schedule → watched batch → checkpoints → trainer (→ resume) → logger → loop.
    """
    config = OmegaConf.to_container(cfg, resolve=True)
    settings = TrainerConfig.from_dict(config["trainer"])
    with distributed_session(settings.device) as context:
        return _train(config, settings, context)


def _train(
    config: dict[str, Any], settings: TrainerConfig, context: DistributedContext
) -> TrainSummary:
    settings.configure_process()
    model_config = make_model_config(config["model_size"])
    variant, loss_options = split_model_group(config["model"])
    loss = make_loss(model_config, variant, **loss_options).to(context.device)
    stream = make_triplet_source(
        config["data"],
        sampler=config.get("sampler"),
        image_size=model_config.image_size,
        batch_size=settings.batch_size,
        seed=settings.seed,
        rank=context.rank,
        world_size=context.world_size,
    )
    optimizer, scheduler = make_optimization(loss, config["optim"], total_steps=settings.steps)
    watch = make_latent_watch(
        stream,
        config["data"],
        sampler=config.get("sampler"),
        image_size=model_config.image_size,
        settings=settings,
    )

    output_dir = Path(config["output_dir"])
    trainer = PretrainTrainer(
        loss,
        optimizer,
        scheduler,
        stream,
        config=settings,
        context=context,
        description=checkpoint_description(
            variant=variant, model_config=model_config, loss_options=loss_options, config=config
        ),
        watch=watch,
        **run_directory(output_dir, config["logger"], keep_checkpoints=settings.keep_checkpoints),
    )
    trainer.start(resume=config["resume"])
    trainer.start_logger(config["logger"], log_dir=output_dir, config=config)
    return trainer.train()


@with_preset("pretrain")
@hydra.main(config_path=CONFIG_PATH, config_name="pretrain", version_base=None)
def main(cfg: DictConfig) -> None:
    """The ``dlam-pretrain`` console script."""
    run(cfg)


if __name__ == "__main__":
    main()
