"""Chunk-generation latency of the flow-matching actor at batch 1.

Usage::

    python -m dlam.bench policy [--views corner2 gripperPOV] [--image-size 64] [--width 128]
        [--depth 4] [--horizon 5] [--num-steps 10] [--action-only] [--repeats 20] [--threads N]
        [--no-compile] [--precision auto|bf16|fp32]

Times :meth:`~dlam.modules.FlowMatchingActor.forward` (conditioning once, then ``num_steps``
Euler steps over the joint action + latent chunk) on one observation: eager and compiled
(:meth:`~dlam.modules.FlowMatchingActor.compile_for_inference`, same weights), in fp32 and, where
the CPU multiplies bf16 natively (AMX, AVX512-BF16) or ``--precision bf16`` forces it, under bf16
autocast, all alternating in one run; prints the medians (and the compile time). Where bf16 is not
native and not forced it prints why it was not timed. The last line is ``chunk_latency_ms=<median
of the compiled actor in the chosen precision>`` (the eager actor with ``--no-compile``).
"""

from __future__ import annotations

import argparse
import statistics
from collections.abc import Sequence

import torch
from tensordict import TensorDict

from dlam.bench.timing import machine_line, set_threads, time_call
from dlam.keys import INSTRUCTION_KEY, STATE_KEY, image_key
from dlam.modules.flow_actor import FlowActorConfig, FlowMatchingActor
from dlam.precision import PRECISIONS, bf16_support, resolve_precision

__all__ = ["main", "time_chunk_generation"]


def time_chunk_generation(
    config: FlowActorConfig,
    *,
    repeats: int = 20,
    warmup: int = 3,
    compiled: bool = True,
    precisions: Sequence[str] = ("fp32", "bf16"),
) -> dict[str, float]:
    """Median seconds of one chunk at batch 1, keyed ``"<eager|compiled>_<precision>"`` for each
    of ``precisions`` (``"fp32"``, ``"bf16"``), plus ``"compile_s"`` (the first compiled calls, one
    per precision) when ``compiled``."""
    actors = {}
    for mode in ("eager", "compiled") if compiled else ("eager",):
        torch.manual_seed(0)
        actor = FlowMatchingActor(config).eval()
        actors[mode] = actor.compile_for_inference() if mode == "compiled" else actor
    size = config.image_size
    obs = TensorDict(
        {
            image_key(v): torch.randint(0, 256, (3, size, size), dtype=torch.uint8)
            for v in config.views
        },
        [],
    )
    if config.state_dim:
        obs.set(STATE_KEY, torch.zeros(config.state_dim))
    obs.set_non_tensor(INSTRUCTION_KEY, config.instructions[0])

    def call(mode: str, precision: str) -> float:
        with torch.autocast("cpu", dtype=torch.bfloat16, enabled=precision == "bf16"):
            return time_call(lambda: actors[mode](obs.clone()))

    runs = [(mode, precision) for mode in actors for precision in precisions]
    result: dict[str, float] = {}
    if compiled:
        result["compile_s"] = sum(call("compiled", precision) for precision in precisions)
    times: dict[str, list[float]] = {f"{mode}_{precision}": [] for mode, precision in runs}
    for _ in range(warmup):
        for run in runs:
            call(*run)
    for _ in range(repeats):
        for mode, precision in runs:
            times[f"{mode}_{precision}"].append(call(mode, precision))
    return result | {name: statistics.median(values) for name, values in times.items()}


def main(argv: Sequence[str] | None = None) -> None:
    """Parse options, time, print ``key=value`` lines."""
    parser = argparse.ArgumentParser(
        prog="python -m dlam.bench policy",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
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
    parser.add_argument("--no-compile", action="store_true", help="time the eager actor only")
    parser.add_argument(
        "--precision",
        choices=PRECISIONS,
        default="auto",
        help="the headline's precision; auto: bf16 where native (then both are timed), else fp32",
    )
    args = parser.parse_args(argv)
    threads = set_threads(args.threads)
    print(machine_line())
    precision = resolve_precision(args.precision, "cpu", announce=False)
    support = bf16_support("cpu")
    precisions = ("fp32", "bf16") if support.native or precision.bf16 else ("fp32",)
    config = FlowActorConfig(
        action_dim=4,
        horizon=args.horizon,
        views=tuple(args.views),
        image_size=args.image_size,
        instructions=("reach the goal",),
        latent_views=() if args.action_only else tuple(args.views),
        num_latents=args.num_latents,
        latent_dim=args.latent_dim,
        state_dim=4,
        width=args.width,
        depth=args.depth,
        num_heads=args.heads,
        num_steps=args.num_steps,
    )
    medians = time_chunk_generation(
        config, repeats=args.repeats, compiled=not args.no_compile, precisions=precisions
    )
    print(f"threads={threads}")
    print(precision)
    if "bf16" not in precisions:
        print(
            f"bf16 not timed: not native on this CPU ({support.reason}); --precision bf16 forces it"
        )
    elif not support.native:
        print(f"bf16 timed although not native on this CPU ({support.reason})")
    print(
        f"views={len(config.views)} latent_streams={len(config.latent_views)} "
        f"horizon={config.horizon} euler_steps={config.num_steps} width={config.width} "
        f"depth={config.depth}"
    )
    if "compile_s" in medians:
        print(f"compile_s={medians.pop('compile_s'):.1f}")
    for name, seconds in medians.items():
        print(f"{name}_chunk_latency_ms={1000 * seconds:.2f}")
    headline = f"{'eager' if args.no_compile else 'compiled'}_{precision.name}"
    print(f"chunk_latency_ms={1000 * medians[headline]:.2f}")
