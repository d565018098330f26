"""The flow-matching actor: configuration, instruction table, network, fast inference, flow
path maths and chunk execution (one concern per module)."""

from dlam.keys import generated_latent_key
from dlam.modules.flow.config import ATTENTION_MODES, LATENT_TOKEN_MODES, FlowActorConfig
from dlam.modules.flow.executor import ChunkExecutor, chunk_executor
from dlam.modules.flow.inference import compile_for_inference
from dlam.modules.flow.instructions import InstructionEmbedding
from dlam.modules.flow.network import FlowMatchingActor, block_causal_mask
from dlam.modules.flow.ode import (
    euler_integrate,
    flow_interpolate,
    flow_target_velocity,
    sample_flow_time,
)

__all__ = [
    "ATTENTION_MODES",
    "LATENT_TOKEN_MODES",
    "ChunkExecutor",
    "FlowActorConfig",
    "FlowMatchingActor",
    "InstructionEmbedding",
    "block_causal_mask",
    "chunk_executor",
    "compile_for_inference",
    "euler_integrate",
    "flow_interpolate",
    "flow_target_velocity",
    "generated_latent_key",
    "sample_flow_time",
]
