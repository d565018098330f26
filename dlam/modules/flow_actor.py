"""The flow-matching actor's former single module, kept as an import path: everything lives in
:mod:`dlam.modules.flow` (``config``, ``instructions``, ``network``, ``inference``, ``ode``,
``executor``)."""

from dlam.modules.flow import (
    ATTENTION_MODES,
    LATENT_TOKEN_MODES,
    ChunkExecutor,
    FlowActorConfig,
    FlowMatchingActor,
    InstructionEmbedding,
    block_causal_mask,
    chunk_executor,
    generated_latent_key,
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
    "generated_latent_key",
]
