"""``"math"`` vs ``"sdpa"`` attention, forward + backward on CPU, in the chosen precision.

Usage::

    python -m dlam.bench attention [--batch-size 32] [--model-size cpu] [--repeats 7] [--threads N]
        [--precision auto|bf16|fp32]

Times one :class:`~dlam.modules.transformer.Attention` layer (qkv projection, attention, output
projection) with both implementations and the same weights, at the shapes of the default
pretraining step: the encoder pass (all four pairs of ``B`` triplets: ``4 B`` sequences of
``K + 2 N`` tokens) and the decoder pass (``3 B`` sequences of ``K + N`` tokens). The two
implementations alternate, and the medians are reported. ``--precision auto`` (the default) runs
bf16 autocast where bf16 is native (AMX, AVX512-BF16) and fp32 elsewhere. The last line is
``ratio=<sdpa time / math time>`` summed over both shapes (above 1: ``math`` is faster).
"""

from __future__ import annotations

import argparse
import statistics
from collections.abc import Sequence
from dataclasses import dataclass

import torch

from dlam.bench.timing import machine_line, set_threads, time_call
from dlam.keys import FORWARD_PAIRS, PAIRS
from dlam.modules import MODEL_PRESETS, ModelConfig
from dlam.modules.transformer import Attention
from dlam.precision import PRECISIONS, Precision, resolve_precision

__all__ = ["AttentionShape", "default_shapes", "main", "time_attention"]


@dataclass(frozen=True)
class AttentionShape:
    """One attention call site: ``batch`` sequences of ``length`` tokens."""

    name: str
    batch: int
    length: int


def default_shapes(config: ModelConfig, batch_size: int) -> list[AttentionShape]:
    """The encoder and decoder attention shapes of one DLAM pretraining step.

    The encoder sees both frames' tokens (``K + 2 N``) under late fusion and one channel-stacked
    grid (``K + N``) under early fusion.
    """
    tokens = (config.image_size // config.patch_size) ** 2
    frames = 1 if getattr(config, "fusion", "late") == "early" else 2
    return [
        AttentionShape("encoder", len(PAIRS) * batch_size, config.num_latents + frames * tokens),
        AttentionShape("decoder", len(FORWARD_PAIRS) * batch_size, config.num_latents + tokens),
    ]


def time_attention(
    config: ModelConfig,
    shape: AttentionShape,
    *,
    repeats: int = 7,
    warmup: int = 2,
    precision: Precision | None = None,
) -> dict[str, float]:
    """Median forward + backward seconds of each implementation at ``shape``, interleaved.

    Args:
        config: supplies width and heads.
        shape: the sequences to attend over.

    Keyword Args:
        repeats: timed calls per implementation.
        warmup: untimed calls per implementation first.
        precision: of the passes; ``None``: ``"auto"`` resolved on the CPU.

    Returns:
        ``{"math": seconds, "sdpa": seconds}``.
    """
    if precision is None:
        precision = resolve_precision("auto", "cpu", announce=False)
    torch.manual_seed(0)
    layers = {
        impl: Attention(config.width, config.num_heads, impl=impl) for impl in ("math", "sdpa")
    }
    layers["sdpa"].load_state_dict(layers["math"].state_dict())
    x = torch.randn(shape.batch, shape.length, config.width)

    def fwd_bwd(layer: Attention) -> None:
        inputs = x.detach().requires_grad_()
        with precision.autocast():
            out = layer(inputs)
        out.float().square().mean().backward()

    times: dict[str, list[float]] = {impl: [] for impl in layers}
    for i in range(warmup + repeats):
        for impl, layer in layers.items():
            seconds = time_call(lambda layer=layer: fwd_bwd(layer))
            if i >= warmup:
                times[impl].append(seconds)
    return {impl: statistics.median(values) for impl, values in times.items()}


def main(argv: Sequence[str] | None = None) -> None:
    """Print per-shape times; the last line is ``ratio=<sdpa / math>``."""
    parser = argparse.ArgumentParser(
        prog="python -m dlam.bench attention",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--batch-size", type=int, default=32, help="triplets per step")
    parser.add_argument("--model-size", choices=sorted(MODEL_PRESETS), default="cpu")
    parser.add_argument("--repeats", type=int, default=7, help="timed calls (median)")
    parser.add_argument("--threads", type=int, default=None, help="torch.set_num_threads")
    parser.add_argument("--precision", choices=PRECISIONS, default="auto")
    args = parser.parse_args(argv)
    threads = set_threads(args.threads)
    print(machine_line())
    precision = resolve_precision(args.precision, "cpu", announce=False)
    config = MODEL_PRESETS[args.model_size]
    head_dim = config.width // config.num_heads
    print(
        f"torch={torch.__version__} threads={threads} model_size={args.model_size} "
        f"width={config.width} heads={config.num_heads} head_dim={head_dim} "
        f"precision={precision.name} fwd+bwd"
    )
    totals = {"math": 0.0, "sdpa": 0.0}
    for shape in default_shapes(config, args.batch_size):
        seconds = time_attention(config, shape, repeats=args.repeats, precision=precision)
        for impl, value in seconds.items():
            totals[impl] += value
        print(
            f"{shape.name}: [{shape.batch}, {shape.length}] math_ms={seconds['math'] * 1e3:.1f} "
            f"sdpa_ms={seconds['sdpa'] * 1e3:.1f} ratio={seconds['sdpa'] / seconds['math']:.2f}"
        )
    print(f"ratio={totals['sdpa'] / totals['math']:.3f}")
