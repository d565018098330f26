"""Process-group helpers for data-parallel training (pretraining, policies) under ``torchrun``
(gloo CPU, NCCL GPU).

``torchrun --nproc_per_node N -m dlam.recipes.pretrain ...`` sets ``RANK``, ``WORLD_SIZE``,
``LOCAL_RANK`` and the rendezvous variables; :func:`init_distributed` reads them. Without them
everything runs in one process and the helpers are no-ops.
"""

from __future__ import annotations

import gc
import os
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass

import torch
import torch.distributed as dist
from torch import nn

__all__ = [
    "DistributedContext",
    "all_reduce_sum",
    "barrier",
    "broadcast_object",
    "cleanup_distributed",
    "distributed_session",
    "init_distributed",
    "resolve_device",
    "wrap_ddp",
]


@dataclass(frozen=True)
class DistributedContext:
    """Where this process sits in the job.

    Attributes:
        rank: global rank.
        world_size: number of processes.
        local_rank: rank on this node (picks the GPU).
        device: this process's device.
    """

    rank: int = 0
    world_size: int = 1
    local_rank: int = 0
    device: torch.device = torch.device("cpu")

    @property
    def distributed(self) -> bool:
        return self.world_size > 1

    @property
    def is_main(self) -> bool:
        return self.rank == 0


def resolve_device(name: str, local_rank: int = 0) -> torch.device:
    """``"auto"`` → ``cuda:<local_rank>`` when CUDA is available, else ``cpu``; ``"cuda"`` gets the
    local rank's GPU; anything else is passed to :class:`torch.device`."""
    if name == "auto":
        name = "cuda" if torch.cuda.is_available() else "cpu"
    if name == "cuda":
        if not torch.cuda.is_available():
            raise RuntimeError("trainer.device='cuda' but CUDA is not available; use device=cpu")
        return torch.device("cuda", local_rank)
    return torch.device(name)


def init_distributed(device: str = "auto") -> DistributedContext:
    """Join the ``torchrun`` process group if the environment describes one.

    Args:
        device: the ``trainer.device`` setting (see :func:`resolve_device`).

    Returns:
        The :class:`DistributedContext`; the process group (gloo for CPU, NCCL for CUDA) is
        initialised when ``WORLD_SIZE > 1``.
    """
    world_size = int(os.environ.get("WORLD_SIZE", "1"))
    rank = int(os.environ.get("RANK", "0"))
    local_rank = int(os.environ.get("LOCAL_RANK", "0"))
    resolved = resolve_device(device, local_rank)
    if world_size > 1 and not dist.is_initialized():
        if resolved.type == "cuda":
            torch.cuda.set_device(resolved)
        dist.init_process_group(
            backend="nccl" if resolved.type == "cuda" else "gloo",
            rank=rank,
            world_size=world_size,
        )
    return DistributedContext(rank, world_size, local_rank, resolved)


def cleanup_distributed(*, synchronize: bool = True) -> None:
    """Destroy the process group if one is up.

    Release every DDP module first (a DDP reducer that outlives the group tears the group down
    from its own destructor). With ``synchronize`` (a normal exit), all ranks meet at a barrier
    and gloo's worker threads get a moment to drop their finished work items: those decrement
    Python-owned tensors and need the GIL, which the group's destructor holds while joining them.

    Keyword Args:
        synchronize: barrier before destroying (``False`` after an error on this rank).
    """
    if not (dist.is_available() and dist.is_initialized()):
        return
    if synchronize and dist.get_world_size() > 1:
        dist.barrier()
    gc.collect()
    time.sleep(0.05)  # releases the GIL for the gloo worker threads
    dist.destroy_process_group()


@contextmanager
def distributed_session(device: str = "auto") -> Iterator[DistributedContext]:
    """:func:`init_distributed` on entry, :func:`cleanup_distributed` on exit.

    A normal exit meets the other ranks at a barrier first; an exception skips it (the other
    ranks may never get there).

    Args:
        device: the ``trainer.device`` setting (see :func:`resolve_device`).

    Yields:
        The :class:`DistributedContext` of this process.
    """
    context = init_distributed(device)
    finished = False
    try:
        yield context
        finished = True
    finally:
        cleanup_distributed(synchronize=finished)


def _active() -> bool:
    return dist.is_available() and dist.is_initialized() and dist.get_world_size() > 1


def all_reduce_sum(tensor: torch.Tensor) -> None:
    """In-place sum over processes (no-op in one process)."""
    if _active():
        dist.all_reduce(tensor, op=dist.ReduceOp.SUM)


def barrier() -> None:
    """Wait for every process (no-op in one process)."""
    if _active():
        dist.barrier()


def broadcast_object(value: object, src: int = 0) -> object:
    """``value`` of rank ``src`` on every process (no-op in one process)."""
    if not _active():
        return value
    box = [value]
    dist.broadcast_object_list(box, src=src)
    return box[0]


def wrap_ddp(module: nn.Module, context: DistributedContext) -> nn.Module:
    """``DistributedDataParallel(module)`` when running distributed, else ``module`` itself.

    DDP averages gradients over processes; with per-rank mean losses over equal shards that
    equals the gradient of the global-batch mean. Parameters are broadcast from rank 0 at wrap
    time, so every process starts from the same weights.
    """
    if not context.distributed:
        return module
    device_ids = [context.device.index] if context.device.type == "cuda" else None
    return nn.parallel.DistributedDataParallel(module, device_ids=device_ids)
