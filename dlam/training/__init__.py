"""Training machinery: the one training loop (pretraining and policies), checkpoints,
optimisation, logging, batch streams, DDP, policy-training factories, and loading what was
trained (pretrained models, policies)."""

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
from dlam.training.data import (
    DATA_SOURCES,
    BatchStream,
    PolicyBatchStream,
    TripletStream,
    make_triplet_source,
    step_generator,
)
from dlam.training.distributed import (
    DistributedContext,
    cleanup_distributed,
    distributed_session,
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
from dlam.training.policy_training import (
    LATENT_SOURCES,
    POLICY_RESUME_MUST_MATCH,
    LatentSource,
    make_actor_config,
    make_latent_source,
    make_policy_stream,
    policy_description,
    policy_variant,
)
from dlam.training.pretrained import Pretrained, checkpoint_description, load_pretrained
from dlam.training.pretraining import RESUME_MUST_MATCH, PretrainTrainer
from dlam.training.trainer import (
    TRAINER_RESUME_MUST_MATCH,
    NonFiniteLossError,
    Trainer,
    TrainerConfig,
    TrainSummary,
    run_directory,
    sum_loss_terms,
)

__all__ = [
    "CHECKPOINT_FORMAT",
    "CHECKPOINT_VERSION",
    "DATA_SOURCES",
    "LATENT_SOURCES",
    "LOGGER_BACKENDS",
    "LOSS_OPTIONS",
    "POLICY_KIND",
    "POLICY_RESUME_MUST_MATCH",
    "RESUME_MUST_MATCH",
    "TRAINER_RESUME_MUST_MATCH",
    "BatchStream",
    "CheckpointError",
    "CheckpointManager",
    "DistributedContext",
    "LatentSource",
    "LoadedPolicy",
    "MetricMeter",
    "NonFiniteLossError",
    "PolicyBatchStream",
    "Pretrained",
    "PretrainTrainer",
    "TrainSummary",
    "Trainer",
    "TrainerConfig",
    "TripletStream",
    "WarmupCosine",
    "checkpoint_description",
    "cleanup_distributed",
    "distributed_session",
    "init_distributed",
    "load_policy",
    "load_pretrained",
    "load_trainer_state",
    "load_weights",
    "make_actor_config",
    "make_latent_source",
    "make_logger",
    "make_loss",
    "make_model_config",
    "make_optimization",
    "make_optimizer",
    "make_policy_stream",
    "make_scheduler",
    "make_triplet_source",
    "param_groups",
    "policy_description",
    "policy_variant",
    "read_checkpoint_config",
    "read_csv_scalars",
    "resolve_checkpoint",
    "resolve_device",
    "run_directory",
    "save_checkpoint",
    "split_model_group",
    "step_generator",
    "sum_loss_terms",
    "truncate_csv_scalars",
    "wrap_ddp",
]
