"""Throughput and MFU of one DLAM pretraining step on CPU, in the precision the hardware suits.

Usage::

    python -m dlam.bench pretrain-step [--precision auto|bf16|fp32] [--batch-size 32] [--steps 5]
        [--variant dlam] [--model-size cpu|paper] [--attn math|sdpa] [--compile] [--threads N]
        [--breakdown]

One run measures (a) the fp32 and the bf16 matmul peaks of this machine (square matmuls, median)
and (b) the full training step on procedural sprite triplets: one encoder pass over all pairs, one
decoder pass over the three forward pairs, the losses, backward and an AdamW step, in the
precision :func:`dlam.precision.resolve_precision` chooses (``auto``: bf16 autocast only where bf16
is native, AMX or AVX512-BF16; fp32 elsewhere). Model FLOPs (forward + backward) are counted once
with :class:`torch.utils.flop_counter.FlopCounterMode` on the eager model. The peak of the precision
the step runs in is measured before every timed step so that both see the same load on a shared
machine; the other precision's peak is measured once. Each peak's matmul side is the largest (up to
``--peak-size``) whose matmul takes at most a quarter second (:func:`~dlam.bench.timing.
bounded_peak_size`): an emulated bf16 matmul runs near 1 GFLOP/s on an AVX2-only CPU, where a
``2048`` side would take 17 s a call. The reported numbers are medians; the run ends within a few
minutes on either kind of CPU with the defaults. It prints ``precision=<the one it ran in>``, both
peaks, and as its last line ``mfu=<achieved GFLOP/s / peak GFLOP/s of that precision>``.

``--breakdown`` profiles one more step with :mod:`torch.profiler` and splits its time into the
matmul kernels (``mm``/``addmm``/``bmm``/convolutions) and everything else: it prints the share of
the step spent outside matmuls and ``matmul_only_mfu``, the MFU the step would reach if everything
else took no time (the ceiling that the matmul shapes alone impose).

On a machine shared with other jobs use ``--threads 1`` (or set ``OMP_WAIT_POLICY=PASSIVE`` before
starting Python): with more runnable processes than cores, libgomp's spin-waiting threads made
element-wise ops up to 50x and the whole step 3-4x slower at 2 threads than at 1. On a quiet
machine 2 threads are faster, and ``PASSIVE`` then costs about a third of the throughput.
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import torch
from tensordict import TensorDict
from torch.utils.flop_counter import FlopCounterMode

from dlam.bench.timing import (
    bounded_peak_size,
    machine_line,
    matmul_peak_gflops,
    set_threads,
    time_call,
)
from dlam.data.synthetic import make_sprite_video, sample_sprite_triplets
from dlam.modules import MODEL_PRESETS, ModelConfig, build_model
from dlam.modules.transformer import Transformer
from dlam.objectives.dlam_loss import DLAMLoss
from dlam.precision import PRECISIONS, Precision, resolve_precision, slow_bf16_message
from dlam.training.optim import gradient_step

__all__ = [
    "StepBreakdown",
    "StepResult",
    "build_step",
    "count_step_flops",
    "main",
    "profile_step",
    "run",
]

# Kernels whose FLOPs FlopCounterMode counts: the time spent in them is the "matmul" time.
_MATMUL_OPS = frozenset(
    {
        "aten::mm",
        "aten::addmm",
        "aten::bmm",
        "aten::baddbmm",
        "aten::mkldnn_convolution",
        "aten::convolution_backward",
    }
)


@dataclass
class StepResult:
    """What one benchmark run measured.

    Attributes:
        precision: the precision the step ran in.
        peaks: median matmul GFLOP/s per precision (``"fp32"``, ``"bf16"``).
        peak_sizes: the matmul side each peak was measured at.
        step_seconds: median seconds of one training step.
        flops_per_step: model FLOPs of one step (forward + backward).
        batch_size: triplets per step.
        compile_seconds: wall time of the first (compiling) step, or ``None`` without compile.
        breakdown: the profiled split of one step, or ``None`` without ``breakdown``.
    """

    precision: Precision
    peaks: dict[str, float]
    peak_sizes: dict[str, int]
    step_seconds: float
    flops_per_step: int
    batch_size: int
    compile_seconds: float | None = None
    breakdown: StepBreakdown | None = None

    @property
    def peak_gflops(self) -> float:
        """The matmul peak of the precision the step ran in (the MFU's denominator)."""
        return self.peaks[self.precision.name]

    @property
    def triplets_per_second(self) -> float:
        return self.batch_size / self.step_seconds

    @property
    def achieved_gflops(self) -> float:
        return self.flops_per_step / self.step_seconds / 1e9

    @property
    def mfu(self) -> float:
        return self.achieved_gflops / self.peak_gflops

    @property
    def matmul_only_mfu(self) -> float | None:
        """MFU if only the matmul kernels took time (profiled split); ``None`` without it."""
        if self.breakdown is None:
            return None
        return self.flops_per_step / self.breakdown.matmul_seconds / 1e9 / self.peak_gflops


def build_step(
    config: ModelConfig,
    variant: str,
    batch_size: int,
    *,
    compile_model: bool = False,
    compile_mode: str | None = None,
    seed: int = 0,
    precision: Precision | None = None,
) -> tuple[Callable[[], None], DLAMLoss]:
    """A closure that runs one full training step on a fixed synthetic triplet batch.

    Args:
        config: model sizes.
        variant: the DLAM variant (loss components and head).
        batch_size: triplets per step.

    Keyword Args:
        compile_model: ``torch.compile`` every Transformer stack (where the FLOPs are); the
            tokenizers, heads and losses stay eager.
        compile_mode: the ``torch.compile`` mode (e.g. ``"max-autotune"``); ``None`` is the
            default mode.
        seed: seed of the weights and the data.
        precision: of the forward pass (bf16 autocast or fp32); ``None``: resolved from
            ``"auto"`` on the CPU.

    Returns:
        ``(step, loss)``: calling ``step()`` does forward, backward, the gradient-norm measurement
        and an AdamW update (:func:`dlam.training.gradient_step`, as the trainer does).
    """
    if precision is None:
        precision = resolve_precision("auto", "cpu", announce=False)
    torch.manual_seed(seed)
    loss = DLAMLoss(*build_model(config, variant), variant=variant)
    if compile_model:
        for module in loss.modules():
            if isinstance(module, Transformer):
                module.compile(mode=compile_mode)
    optimizer = torch.optim.AdamW(loss.parameters(), lr=1e-4)
    video = make_sprite_video(8, 16, image_size=config.image_size, seed=seed)
    batch: TensorDict = sample_sprite_triplets(
        video, batch_size, gap=2, generator=torch.Generator().manual_seed(seed)
    )

    def step() -> None:
        with precision.autocast():
            total = DLAMLoss.total(loss(batch))
        gradient_step(total, optimizer)

    return step, loss


@dataclass
class StepBreakdown:
    """Where one profiled training step spends its CPU time.

    Attributes:
        matmul_seconds: self time of the matmul and convolution kernels.
        total_seconds: self time of all operators.
    """

    matmul_seconds: float
    total_seconds: float

    @property
    def other_share(self) -> float:
        """Fraction of the step outside matmul kernels (element-wise ops, copies, reductions)."""
        return 1.0 - self.matmul_seconds / self.total_seconds


def profile_step(step: Callable[[], None]) -> StepBreakdown:
    """Profile one ``step()`` and split its operator self time into matmul kernels and the rest."""
    with torch.profiler.profile(activities=[torch.profiler.ProfilerActivity.CPU]) as prof:
        step()
    events = prof.key_averages()
    total = sum(event.self_cpu_time_total for event in events)
    matmul = sum(event.self_cpu_time_total for event in events if event.key in _MATMUL_OPS)
    return StepBreakdown(matmul_seconds=matmul / 1e6, total_seconds=total / 1e6)


def count_step_flops(step: Callable[[], None]) -> int:
    """Model FLOPs (matmuls, convolutions, attention; forward + backward) of one ``step()``."""
    counter = FlopCounterMode(display=False)
    with counter:
        step()
    return counter.get_total_flops()


def run(
    config: ModelConfig,
    *,
    precision: Precision | str = "auto",
    variant: str = "dlam",
    batch_size: int = 32,
    steps: int = 5,
    warmup: int = 2,
    compile_model: bool = False,
    compile_mode: str | None = None,
    peak_size: int = 2048,
    breakdown: bool = False,
) -> StepResult:
    """Measure the peak and the training step, interleaved; see the module docstring.

    Args:
        config: model sizes.

    Keyword Args:
        precision: of the step (a setting, resolved on the CPU, or a resolved one).
        variant: the DLAM variant.
        batch_size: triplets per step.
        steps: timed steps (each preceded by a peak measurement of their precision).
        warmup: untimed steps first (the first one compiles under ``compile_model``).
        compile_model: ``torch.compile`` the Transformer stacks.
        compile_mode: its mode (``None``: the default).
        peak_size: the largest side of the square matmuls that measure the peaks.
        breakdown: profile one more step (:func:`profile_step`) into ``result.breakdown``.
    """
    if steps < 1:
        raise ValueError(f"steps must be >= 1, got {steps}")
    if isinstance(precision, str):
        precision = resolve_precision(precision, "cpu", announce=False)
    dtypes = {"fp32": torch.float32, "bf16": torch.bfloat16}
    sizes = {name: bounded_peak_size(dtype, max_size=peak_size) for name, dtype in dtypes.items()}
    ran, other = precision.name, "bf16" if precision.name == "fp32" else "fp32"
    peaks = {other: matmul_peak_gflops(sizes[other], repeats=3, warmup=1, dtype=dtypes[other])}
    if compile_model:
        # FLOPs are counted on an eager twin with the same weights (same maths, no tracing).
        eager_step, _ = build_step(config, variant, batch_size, precision=precision)
        flops = count_step_flops(eager_step)
        del eager_step
        step, _ = build_step(
            config,
            variant,
            batch_size,
            compile_model=True,
            compile_mode=compile_mode,
            precision=precision,
        )
        compile_seconds: float | None = time_call(step)
        warmup = max(warmup - 1, 0)
    else:
        step, _ = build_step(config, variant, batch_size, precision=precision)
        flops = count_step_flops(step)
        compile_seconds = None
    for _ in range(warmup):
        step()
    ran_peaks, times = [], []
    for _ in range(steps):
        ran_peaks.append(matmul_peak_gflops(sizes[ran], dtype=dtypes[ran]))
        times.append(time_call(step))
    peaks[ran] = statistics.median(ran_peaks)
    return StepResult(
        precision=precision,
        peaks=peaks,
        peak_sizes=sizes,
        step_seconds=statistics.median(times),
        flops_per_step=flops,
        batch_size=batch_size,
        compile_seconds=compile_seconds,
        breakdown=profile_step(step) if breakdown else None,
    )


def _parse(argv: Sequence[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(
        prog="python -m dlam.bench pretrain-step",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument(
        "--precision",
        choices=PRECISIONS,
        default="auto",
        help="auto: bf16 autocast where bf16 is native (AMX, AVX512-BF16), else fp32",
    )
    parser.add_argument("--batch-size", type=int, default=32, help="triplets per step")
    parser.add_argument("--steps", type=int, default=5, help="timed steps (median)")
    parser.add_argument("--warmup", type=int, default=2, help="untimed steps first")
    parser.add_argument("--variant", default="dlam", help="DLAM variant")
    parser.add_argument("--model-size", choices=sorted(MODEL_PRESETS), default="cpu")
    parser.add_argument(
        "--attn", choices=("math", "sdpa"), default=None, help="attention (default: the preset's)"
    )
    parser.add_argument(
        "--compile", action="store_true", help="torch.compile the Transformer stacks"
    )
    parser.add_argument(
        "--compile-mode", default=None, help="torch.compile mode, e.g. max-autotune (--compile)"
    )
    parser.add_argument(
        "--threads", type=int, default=None, help="torch.set_num_threads (default: torch's)"
    )
    parser.add_argument(
        "--image-size", type=int, default=None, help="override the preset's frame side"
    )
    parser.add_argument(
        "--width", type=int, default=None, help="override the preset's width (tiny smoke runs)"
    )
    parser.add_argument("--heads", type=int, default=None, help="override the preset's heads")
    parser.add_argument("--depth", type=int, default=None, help="override both depths")
    parser.add_argument(
        "--fusion", choices=("late", "early"), default=None, help="encoder fusion (preset's)"
    )
    parser.add_argument(
        "--peak-size",
        type=int,
        default=2048,
        help="largest side of the peak-measuring matmuls (smaller where a dtype is slow)",
    )
    parser.add_argument(
        "--breakdown",
        action="store_true",
        help="profile one step: time outside matmuls and the matmul-only MFU ceiling",
    )
    return parser.parse_args(argv)


def _config(args: argparse.Namespace) -> ModelConfig:
    overrides: dict[str, object] = {}
    if args.attn is not None:
        overrides["attn_impl"] = args.attn
    if args.image_size is not None:
        overrides["image_size"] = args.image_size
    if args.width is not None:
        overrides["width"] = args.width
    if args.heads is not None:
        overrides["num_heads"] = args.heads
    if args.depth is not None:
        overrides["encoder_depth"] = overrides["decoder_depth"] = args.depth
    if args.fusion is not None:
        overrides["fusion"] = args.fusion
    return replace(MODEL_PRESETS[args.model_size], **overrides)


def main(argv: Sequence[str] | None = None) -> None:
    """Run the benchmark and print its numbers; the last line is ``mfu=<ratio>``."""
    args = _parse(argv)
    threads = set_threads(args.threads)
    print(machine_line())
    config = _config(args)
    precision = resolve_precision(args.precision, "cpu", announce=False)
    # printed, not only warned: the printout is the benchmark's record
    slow = slow_bf16_message("cpu") if precision.bf16 else None
    if slow is not None:
        print(f"warning: {slow}")
    print(
        f"torch={torch.__version__} threads={threads} model_size={args.model_size} "
        f"variant={args.variant} attn={config.attn_impl} batch_size={args.batch_size} "
        f"image_size={config.image_size} width={config.width} "
        f"depth={config.encoder_depth}+{config.decoder_depth} fusion={config.fusion} "
        f"compile={args.compile}{f' mode={args.compile_mode}' if args.compile_mode else ''}"
    )
    start = time.perf_counter()
    print(precision)
    result = run(
        config,
        precision=precision,
        variant=args.variant,
        batch_size=args.batch_size,
        steps=args.steps,
        warmup=args.warmup,
        compile_model=args.compile,
        compile_mode=args.compile_mode,
        peak_size=args.peak_size,
        breakdown=args.breakdown,
    )
    if result.compile_seconds is not None:
        print(f"compile_step_s={result.compile_seconds:.1f}")
    for name in ("fp32", "bf16"):
        print(
            f"peak_{name}_matmul_gflops={result.peaks[name]:.1f} "
            f"(side {result.peak_sizes[name]}{', the step' if name == precision.name else ''})"
        )
    print(f"flops_per_step_gflop={result.flops_per_step / 1e9:.2f}")
    print(f"step_s={result.step_seconds:.3f} (median of {args.steps})")
    print(f"triplets_per_s={result.triplets_per_second:.2f}")
    print(f"achieved_gflops={result.achieved_gflops:.1f}")
    if result.breakdown is not None:
        print(f"profiled_step_s={result.breakdown.total_seconds:.3f}")
        print(f"time_outside_matmuls={result.breakdown.other_share:.2f}")
        print(f"matmul_only_mfu={result.matmul_only_mfu:.3f}")
    print(f"bench_wall_s={time.perf_counter() - start:.1f}")
    print(f"mfu={result.mfu:.3f}")
