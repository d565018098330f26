"""Fast chunk generation for the flow-matching actor: cached conditioning attention and
compilation.

Conditioning tokens attend to conditioning tokens only, so their keys and values in every block
do not depend on the noisy chunk: :func:`condition_cache` computes them once per chunk and
:func:`cached_chunk_pass` runs only the chunk tokens through the blocks at every Euler step (the
same result as a full :class:`~dlam.modules.Transformer` pass, with fewer tokens).
:func:`compile_for_inference` compiles the image encoders and the denoising loop of an actor
with ``torch.compile`` and inductor's weight freezing.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

import torch
from torch import nn

from dlam.modules.transformer import Transformer

if TYPE_CHECKING:
    from dlam.modules.flow.network import FlowMatchingActor

__all__ = [
    "KeyValueCache",
    "attention_heads",
    "cached_chunk_pass",
    "compile_for_inference",
    "compiled_frozen",
    "condition_cache",
]

#: Per block, the keys and values of the conditioning tokens, ``[B, heads, Nc, head_dim]`` each.
KeyValueCache = Sequence[tuple[torch.Tensor, torch.Tensor]]


def attention_heads(attn: nn.Module, x: torch.Tensor) -> tuple[torch.Tensor, ...]:
    """q, k, v ``[B, heads, N, head_dim]`` of an :class:`~dlam.modules.Attention` on
    ``x [B, N, width]``."""
    batch, length, _ = x.shape
    qkv = attn.qkv(x).view(batch, length, 3, attn.num_heads, attn.head_dim)
    return qkv.permute(2, 0, 3, 1, 4).unbind(0)


def condition_cache(
    transformer: Transformer, condition: torch.Tensor
) -> list[tuple[torch.Tensor, torch.Tensor]]:
    """Per block of ``transformer``, the keys and values of the conditioning tokens.

    Args:
        transformer: the actor's :class:`~dlam.modules.Transformer`.
        condition: conditioning tokens ``[B, Nc, width]``.

    Returns:
        One ``(k, v)`` pair ``[B, heads, Nc, head_dim]`` per block (a :data:`KeyValueCache`).
    """
    cache, h = [], condition
    for block in transformer.blocks:
        _, k, v = attention_heads(block.attn, block.norm1(h))
        cache.append((k, v))
        h = block(h)
    return cache


def cached_chunk_pass(
    transformer: Transformer, cache: KeyValueCache, x: torch.Tensor, mask: torch.Tensor
) -> torch.Tensor:
    """The chunk tokens through ``transformer``, attending to the cached conditioning.

    Args:
        transformer: the :class:`~dlam.modules.Transformer` the cache was computed with.
        cache: :func:`condition_cache` of the conditioning tokens.
        x: chunk tokens ``[B, Nx, width]``.
        mask: bool ``[Nx, Nc + Nx]`` (True = attend): the chunk rows of the full mask.

    Returns:
        The normed outputs of the chunk tokens ``[B, Nx, width]`` (as the chunk part of
        ``transformer(cat([condition, x]), full_mask)``).
    """
    batch, length, width = x.shape
    for block, (k_cond, v_cond) in zip(transformer.blocks, cache, strict=True):
        attn = block.attn
        q, k, v = attention_heads(attn, block.norm1(x))
        k = torch.cat([k_cond.to(k.dtype), k], dim=2)
        v = torch.cat([v_cond.to(v.dtype), v], dim=2)
        scores = ((q * attn.head_dim**-0.5) @ k.transpose(-2, -1)).masked_fill(~mask, float("-inf"))
        out = (scores.softmax(dim=-1) @ v).transpose(1, 2).reshape(batch, length, width)
        x = x + attn.proj(out)
        x = x + block.mlp(block.norm2(x))
    return transformer.norm(x)


def compiled_frozen(fn: Callable[..., Any]) -> Callable[..., Any]:
    """``torch.compile(fn)`` with inductor's ``freezing`` and ``cpp_wrapper`` on whenever it
    (re)compiles.

    Freezing folds the weights into the graph as constants and pre-packs them for oneDNN; the
    C++ wrapper launches the graph's kernels from C++ instead of Python, whose per-kernel cost
    is most of a batch-1 chunk's time (a few hundred small GEMMs). Both are read from the
    inductor config when a call compiles (``torch.compile``'s ``options`` do not switch
    freezing on), hence the patch around every call.
    """
    from torch._inductor import config as inductor_config

    compiled = torch.compile(fn, dynamic=False)

    @functools.wraps(fn)
    def call(*args: Any, **kwargs: Any) -> Any:
        with inductor_config.patch(freezing=True, cpp_wrapper=True):
            return compiled(*args, **kwargs)

    return call


def compile_for_inference(actor: FlowMatchingActor) -> FlowMatchingActor:
    """Compile an actor's chunk generation with ``torch.compile`` and inductor's weight freezing.

    The image encoders and :meth:`~dlam.modules.FlowMatchingActor.denoise` (where the time
    goes: the conditioning's keys and values, then every Euler step, unrolled into one graph)
    of this instance are replaced by compiled versions whose weights are folded in as constants
    and whose kernels are launched from C++ (:func:`compiled_frozen`), which removes the per-op
    overhead that dominates at batch 1. An evaluation switch: weights changed afterwards are not
    seen, so load the checkpoint first. Each new input shape or autocast state compiles once
    (one to two minutes on a CPU: the Euler loop is unrolled); outputs match the eager ones
    within float tolerance.

    Args:
        actor: the :class:`~dlam.modules.FlowMatchingActor`, changed in place.

    Returns:
        ``actor``.
    """
    for encoder in actor.image_encoders.values():
        encoder.forward = compiled_frozen(encoder.forward)
    actor.denoise = compiled_frozen(actor.denoise)
    return actor
