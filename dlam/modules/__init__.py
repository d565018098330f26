"""Networks and operators: tokenizer, relational encoder, Gaussian head, decoder, quantizer,
flow-matching actor."""

from dlam.modules.config import (
    MODEL_PRESETS,
    ModelConfig,
    build_decoder,
    build_encoder,
    build_model,
)
from dlam.modules.decoder import LatentScaleNorm, SourceConditionedDecoder
from dlam.modules.encoder import RelationalEncoder, TransitionEncoder, TransitionOutput
from dlam.modules.flow import (
    ChunkExecutor,
    FlowActorConfig,
    FlowMatchingActor,
    InstructionEmbedding,
    block_causal_mask,
    chunk_executor,
    compile_for_inference,
    euler_integrate,
    flow_interpolate,
    flow_target_velocity,
    generated_latent_key,
    sample_flow_time,
)
from dlam.modules.gaussian import (
    HEAD_MODES,
    GaussianHead,
    GaussianPosterior,
    LatentNormal,
    LogVarToScale,
    posterior_distribution,
)
from dlam.modules.image_encoder import IMAGE_ENCODERS, ConvImageEncoder, make_image_encoder
from dlam.modules.normalization import (
    NORMALIZATION_MODES,
    FeatureStats,
    Normalizer,
    compute_feature_stats,
)
from dlam.modules.operators import (
    compose_additive,
    compose_gaussians,
    compose_sequence,
    reverse_gaussian,
)
from dlam.modules.quantizer import VectorQuantizer
from dlam.modules.tokenizer import PatchTokenizer, frames_to_float, unpatchify
from dlam.modules.transformer import Attention, Transformer, TransformerBlock
from dlam.modules.triplet import TripletDecoder, TripletEncoder, check_frames, encoder_out_keys

__all__ = [
    "HEAD_MODES",
    "MODEL_PRESETS",
    "NORMALIZATION_MODES",
    "FeatureStats",
    "Normalizer",
    "compute_feature_stats",
    "Attention",
    "GaussianHead",
    "GaussianPosterior",
    "LatentNormal",
    "LogVarToScale",
    "LatentScaleNorm",
    "ModelConfig",
    "PatchTokenizer",
    "RelationalEncoder",
    "SourceConditionedDecoder",
    "Transformer",
    "TransformerBlock",
    "TransitionEncoder",
    "TransitionOutput",
    "TripletDecoder",
    "TripletEncoder",
    "VectorQuantizer",
    "build_decoder",
    "build_encoder",
    "build_model",
    "check_frames",
    "compose_additive",
    "compose_gaussians",
    "compose_sequence",
    "encoder_out_keys",
    "frames_to_float",
    "posterior_distribution",
    "reverse_gaussian",
    "unpatchify",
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
    "IMAGE_ENCODERS",
    "ConvImageEncoder",
    "make_image_encoder",
]
