"""Pre-norm Transformer blocks shared by the encoder, the decoder and the policy.

Attention comes in two implementations with identical maths: ``"math"`` (matmul, softmax, matmul)
and ``"sdpa"`` (:func:`torch.nn.functional.scaled_dot_product_attention`). On an Intel Xeon
with AMX, in bf16, the fused kernel's backward was measured slower than the plain one, so ``"math"``
is the default; ``python -m dlam.bench attention`` measures both on the hardware at hand.
"""

from __future__ import annotations

from typing import Literal

import torch
import torch.nn.functional as F
from torch import nn

__all__ = ["Attention", "Transformer", "TransformerBlock", "AttentionImpl"]

AttentionImpl = Literal["math", "sdpa"]
_ATTENTION_IMPLS = ("math", "sdpa")


class Attention(nn.Module):
    """Multi-head self-attention.

    Args:
        width (int): token width; must be divisible by ``num_heads``.
        num_heads (int): number of heads.

    Keyword Args:
        impl (str): ``"math"`` or ``"sdpa"``. Defaults to ``"math"``.

    Shape:
        - x: ``[B, N, width]``; mask (optional, bool, True = attend): ``[N, N]``/``[B, 1, N, N]``.
        - output: ``[B, N, width]``.
    """

    def __init__(self, width: int, num_heads: int, *, impl: AttentionImpl = "math") -> None:
        super().__init__()
        if width % num_heads:
            raise ValueError(f"width={width} is not divisible by num_heads={num_heads}")
        if impl not in _ATTENTION_IMPLS:
            raise ValueError(f"impl={impl!r}; expected one of {_ATTENTION_IMPLS}")
        self.num_heads = num_heads
        self.head_dim = width // num_heads
        self.impl = impl
        self.qkv = nn.Linear(width, 3 * width)
        self.proj = nn.Linear(width, width)

    def forward(self, x: torch.Tensor, mask: torch.Tensor | None = None) -> torch.Tensor:
        batch, length, width = x.shape
        qkv = self.qkv(x).view(batch, length, 3, self.num_heads, self.head_dim)
        q, k, v = qkv.permute(2, 0, 3, 1, 4).unbind(0)  # each [B, heads, N, head_dim]
        if self.impl == "sdpa":
            out = F.scaled_dot_product_attention(q, k, v, attn_mask=mask)
        else:
            scores = (q * self.head_dim**-0.5) @ k.transpose(-2, -1)
            if mask is not None:
                scores = scores.masked_fill(~mask, float("-inf"))
            out = scores.softmax(dim=-1) @ v
        return self.proj(out.transpose(1, 2).reshape(batch, length, width))


class TransformerBlock(nn.Module):
    """Pre-norm block: ``x + attn(norm(x))`` then ``x + mlp(norm(x))``.

    Shape:
        ``[B, N, width]`` in and out.
    """

    def __init__(
        self,
        width: int,
        num_heads: int,
        *,
        mlp_ratio: float = 4.0,
        attn_impl: AttentionImpl = "math",
    ) -> None:
        super().__init__()
        hidden = int(width * mlp_ratio)
        self.norm1 = nn.LayerNorm(width)
        self.attn = Attention(width, num_heads, impl=attn_impl)
        self.norm2 = nn.LayerNorm(width)
        self.mlp = nn.Sequential(nn.Linear(width, hidden), nn.GELU(), nn.Linear(hidden, width))

    def forward(self, x: torch.Tensor, mask: torch.Tensor | None = None) -> torch.Tensor:
        x = x + self.attn(self.norm1(x), mask)
        return x + self.mlp(self.norm2(x))


class Transformer(nn.Module):
    """A stack of :class:`TransformerBlock` followed by a final LayerNorm.

    Args:
        width (int): token width.
        depth (int): number of blocks.
        num_heads (int): attention heads per block.

    Keyword Args:
        mlp_ratio (float): hidden width of the MLP relative to ``width``. Defaults to 4.
        attn_impl (str): ``"math"`` or ``"sdpa"``. Defaults to ``"math"``.

    Shape:
        ``[B, N, width]`` in and out.
    """

    def __init__(
        self,
        width: int,
        depth: int,
        num_heads: int,
        *,
        mlp_ratio: float = 4.0,
        attn_impl: AttentionImpl = "math",
    ) -> None:
        super().__init__()
        self.blocks = nn.ModuleList(
            TransformerBlock(width, num_heads, mlp_ratio=mlp_ratio, attn_impl=attn_impl)
            for _ in range(depth)
        )
        self.norm = nn.LayerNorm(width)

    def forward(self, x: torch.Tensor, mask: torch.Tensor | None = None) -> torch.Tensor:
        for block in self.blocks:
            x = block(x, mask)
        return self.norm(x)
