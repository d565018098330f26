"""Training machinery: the loop, checkpoints, optimisation, logging, data streams, DDP, and
loading what was trained (pretrained models, policies)."""

from dlam.training.checkpoint import (
    CHECKPOINT_FORMAT,
    CHECKPOINT_VERSION,
    CheckpointError,
    CheckpointManager,
    load_trainer_state,
    load_weights,
    read_checkpoint_config,
    resolve_checkpoint,
    save_checkpoint,
)
from dlam.training.data import DATA_SOURCES, TripletStream, make_triplet_source, step_generator
from dlam.training.distributed import (
    DistributedContext,
    cleanup_distributed,
    init_distributed,
    resolve_device,
    wrap_ddp,
)
from dlam.training.logging import (
    LOGGER_BACKENDS,
    make_logger,
    read_csv_scalars,
    truncate_csv_scalars,
)
from dlam.training.metrics import MetricMeter
from dlam.training.model import LOSS_OPTIONS, make_loss, make_model_config, split_model_group
from dlam.training.optim import (
    WarmupCosine,
    make_optimization,
    make_optimizer,
    make_scheduler,
    param_groups,
)
from dlam.training.policy import POLICY_KIND, LoadedPolicy, load_policy
from dlam.training.pretrained import Pretrained, checkpoint_description, load_pretrained
from dlam.training.trainer import (
    RESUME_MUST_MATCH,
    NonFiniteLossError,
    PretrainTrainer,
    TrainerConfig,
    TrainSummary,
)

__all__ = [
    "CHECKPOINT_FORMAT",
    "CHECKPOINT_VERSION",
    "DATA_SOURCES",
    "LOGGER_BACKENDS",
    "LOSS_OPTIONS",
    "POLICY_KIND",
    "RESUME_MUST_MATCH",
    "CheckpointError",
    "CheckpointManager",
    "DistributedContext",
    "LoadedPolicy",
    "MetricMeter",
    "NonFiniteLossError",
    "Pretrained",
    "PretrainTrainer",
    "TrainSummary",
    "TrainerConfig",
    "TripletStream",
    "WarmupCosine",
    "checkpoint_description",
    "cleanup_distributed",
    "init_distributed",
    "load_policy",
    "load_pretrained",
    "load_trainer_state",
    "load_weights",
    "make_logger",
    "make_loss",
    "make_model_config",
    "make_optimization",
    "make_optimizer",
    "make_scheduler",
    "make_triplet_source",
    "param_groups",
    "read_checkpoint_config",
    "read_csv_scalars",
    "resolve_checkpoint",
    "resolve_device",
    "save_checkpoint",
    "split_model_group",
    "step_generator",
    "truncate_csv_scalars",
    "wrap_ddp",
]
