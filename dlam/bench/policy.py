"""Chunk-generation latency of the flow-matching actor at batch 1.

Usage::

    python -m dlam.bench policy [--views corner2 gripperPOV] [--image-size 64] [--width 128]
        [--depth 4] [--horizon 5] [--num-steps 10] [--action-only] [--repeats 20] [--threads N]

Times :meth:`~dlam.modules.FlowMatchingActor.forward` (conditioning once, then ``num_steps``
Euler steps over the joint action + latent chunk) on one observation, in fp32 and under bf16
autocast, alternating; prints the medians. The last line is ``chunk_latency_ms=<bf16 median>``.
"""

from __future__ import annotations

import argparse
import statistics
from collections.abc import Sequence

import torch
from tensordict import TensorDict

from dlam.bench.timing import set_threads, time_call
from dlam.keys import INSTRUCTION_KEY, STATE_KEY, image_key
from dlam.modules.flow_actor import FlowActorConfig, FlowMatchingActor

__all__ = ["main", "time_chunk_generation"]


def time_chunk_generation(
    config: FlowActorConfig, *, repeats: int = 20, warmup: int = 3
) -> dict[str, float]:
    """Median seconds of one chunk at batch 1: ``{"fp32": s, "bf16": s}``."""
    torch.manual_seed(0)
    actor = FlowMatchingActor(config).eval()
    size = config.image_size
    obs = TensorDict(
        {image_key(v): torch.randint(0, 256, (3, size, size), dtype=torch.uint8)
         for v in config.views},
        [],
    )
    if config.state_dim:
        obs.set(STATE_KEY, torch.zeros(config.state_dim))
    obs.set_non_tensor(INSTRUCTION_KEY, config.instructions[0])

    def call(dtype: str) -> float:
        with torch.autocast("cpu", dtype=torch.bfloat16, enabled=dtype == "bf16"):
            return time_call(lambda: actor(obs.clone()))

    times: dict[str, list[float]] = {"fp32": [], "bf16": []}
    for _ in range(warmup):
        for dtype in times:
            call(dtype)
    for _ in range(repeats):
        for dtype in times:
            times[dtype].append(call(dtype))
    return {dtype: statistics.median(values) for dtype, values in times.items()}


def main(argv: Sequence[str] | None = None) -> None:
    """Parse options, time, print ``key=value`` lines."""
    parser = argparse.ArgumentParser(prog="python -m dlam.bench policy", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--views", nargs="+", default=["corner2", "gripperPOV"])
    parser.add_argument("--image-size", type=int, default=64)
    parser.add_argument("--width", type=int, default=128)
    parser.add_argument("--depth", type=int, default=4)
    parser.add_argument("--heads", type=int, default=4)
    parser.add_argument("--horizon", type=int, default=5)
    parser.add_argument("--num-steps", type=int, default=10)
    parser.add_argument("--num-latents", type=int, default=4)
    parser.add_argument("--latent-dim", type=int, default=32)
    parser.add_argument("--action-only", action="store_true")
    parser.add_argument("--repeats", type=int, default=20)
    parser.add_argument("--threads", type=int, default=None)
    args = parser.parse_args(argv)
    threads = set_threads(args.threads)
    config = FlowActorConfig(
        action_dim=4, horizon=args.horizon, views=tuple(args.views), image_size=args.image_size,
        instructions=("reach the goal",),
        latent_views=() if args.action_only else tuple(args.views),
        num_latents=args.num_latents, latent_dim=args.latent_dim, state_dim=4,
        width=args.width, depth=args.depth, num_heads=args.heads, num_steps=args.num_steps,
    )
    medians = time_chunk_generation(config, repeats=args.repeats)
    print(f"threads={threads}")
    print(f"views={len(config.views)} latent_streams={len(config.latent_views)} "
          f"horizon={config.horizon} euler_steps={config.num_steps} width={config.width} "
          f"depth={config.depth}")
    print(f"fp32_chunk_latency_ms={1000 * medians['fp32']:.2f}")
    print(f"chunk_latency_ms={1000 * medians['bf16']:.2f}")
