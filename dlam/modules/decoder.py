"""Source-conditioned decoder: reconstructs the target frame from the source frame and the means."""

from __future__ import annotations

import torch
import torch.distributed as dist
from torch import nn

from dlam.modules.tokenizer import PatchTokenizer, StemKind, unpatchify
from dlam.modules.transformer import AttentionImpl, Transformer

__all__ = ["LatentScaleNorm", "SourceConditionedDecoder"]


def _global_rms(x: torch.Tensor) -> torch.Tensor:
    """The root mean square of ``x`` over every process of the default group (if any)."""
    if not (dist.is_available() and dist.is_initialized()) or dist.get_world_size() == 1:
        return x.square().mean().sqrt()
    stats = torch.stack([x.square().sum(), torch.tensor(x.numel(), dtype=x.dtype, device=x.device)])
    dist.all_reduce(stats)
    return (stats[0] / stats[1]).sqrt()


class LatentScaleNorm(nn.Module):
    """Divides the means by one scalar, their root mean square, so the decoder reads them at
    unit scale however small the KL prior has made them.

    In training the scale is that of the batch (over ``B, K, d``, not differentiated) and a
    running average of it is kept; in evaluation the running average is used, as
    :class:`torch.nn.BatchNorm1d` does. Under data parallelism the batch is the global one:
    the squares are summed over the processes (as :class:`torch.nn.SyncBatchNorm` does), so
    N processes train as one process on their joint batch. One scalar for all tokens and
    dimensions keeps the geometry of the latent space (sums, negation, ratios of lengths) and
    maps z = 0 to 0.

    Args:
        momentum (float): weight of each new batch in the running average. Defaults to 0.01.
        eps (float): added to the scale. Defaults to 1e-8.

    Shape:
        - loc: ``[B, K, d]``; output: same.
    """

    def __init__(self, momentum: float = 0.01, eps: float = 1e-8) -> None:
        super().__init__()
        if not 0 < momentum <= 1:
            raise ValueError(f"momentum must lie in (0, 1], got {momentum}")
        self.momentum = momentum
        self.eps = eps
        self.register_buffer("running_rms", torch.ones(()))

    def forward(self, loc: torch.Tensor) -> torch.Tensor:
        if self.training:
            with torch.no_grad():
                rms = _global_rms(loc.detach().float())
                self.running_rms.lerp_(rms, self.momentum)
        else:
            rms = self.running_rms
        return loc / (rms + self.eps).to(loc.dtype)


class SourceConditionedDecoder(nn.Module):
    """``Ô_j = D(O_i, μ_i^j)``: a Transformer over the source patches and K projected mean tokens.

    The decoder never sees a posterior sample or a log-variance, only the mean tokens.

    Args:
        image_size, patch_size, width, depth, num_heads: sizes of the tokenizer and Transformer.
        num_latents (int): K.
        latent_dim (int): d.

    Keyword Args:
        channels (int): image channels. Defaults to 3.
        mlp_ratio (float): MLP width ratio. Defaults to 4.
        stem (str): tokenizer stem. Defaults to ``"patch"``.
        attn_impl (str): ``"math"`` or ``"sdpa"``. Defaults to ``"math"``.
        source_mask_ratio (float): a departure from the paper, off (0) by default: in training
            mode this fraction of the source patch tokens is replaced by a learned mask token
            (drawn per example from the global torch RNG), so that copying the source cannot
            explain the target and the means have to carry the change. Evaluation always sees
            the whole source.
        latent_broadcast (bool): a departure from the paper, off by default: besides the K mean
            tokens, a linear map of all K·d means is added to every source token, a direct
            conditioning path that does not depend on attention learning to read the latent
            tokens first.
        latent_norm (bool): a departure from the paper, off by default: the decoder reads the
            means divided by their root mean square (:class:`LatentScaleNorm`), so that the
            scale to which the KL prior shrinks them does not set how strongly it can use them.

    Shape:
        - source: float ``[B, C, H, W]`` in [0, 1]; loc: ``[B, K, d]``.
        - output: ``[B, C, H, W]`` (unbounded; the loss and metrics compare it with [0, 1] frames).
    """

    def __init__(
        self,
        image_size: int,
        patch_size: int,
        width: int,
        depth: int,
        num_heads: int,
        num_latents: int,
        latent_dim: int,
        *,
        channels: int = 3,
        mlp_ratio: float = 4.0,
        stem: StemKind = "patch",
        attn_impl: AttentionImpl = "math",
        source_mask_ratio: float = 0.0,
        latent_broadcast: bool = False,
        latent_norm: bool = False,
    ) -> None:
        super().__init__()
        if not 0 <= source_mask_ratio < 1:
            raise ValueError(f"source_mask_ratio must lie in [0, 1), got {source_mask_ratio}")
        self.source_mask_ratio = source_mask_ratio
        self.mask_token = nn.Parameter(torch.zeros(width)) if source_mask_ratio else None
        self.num_latents = num_latents
        self.latent_dim = latent_dim
        self.patch_size = patch_size
        self.tokenizer = PatchTokenizer(image_size, patch_size, width, channels=channels, stem=stem)
        self.latent_norm = LatentScaleNorm() if latent_norm else None
        self.latent_proj = nn.Linear(latent_dim, width)
        self.broadcast_proj = (
            nn.Linear(num_latents * latent_dim, width) if latent_broadcast else None
        )
        self.slot_embed = nn.Parameter(torch.randn(num_latents, width) * 0.02)
        self.transformer = Transformer(
            width, depth, num_heads, mlp_ratio=mlp_ratio, attn_impl=attn_impl
        )
        self.to_pixels = nn.Linear(width, channels * patch_size * patch_size)
        nn.init.zeros_(self.to_pixels.weight)
        nn.init.constant_(self.to_pixels.bias, 0.5)

    def forward(self, source: torch.Tensor, loc: torch.Tensor) -> torch.Tensor:
        if loc.shape[-2:] != (self.num_latents, self.latent_dim):
            raise ValueError(
                f"latent means have shape {tuple(loc.shape)}; the decoder expects "
                f"[B, {self.num_latents}, {self.latent_dim}]"
            )
        tokens = self.tokenizer(source)
        if self.training and self.mask_token is not None:
            masked = torch.rand(tokens.shape[:2], device=tokens.device) < self.source_mask_ratio
            tokens = torch.where(masked[..., None], self.mask_token.to(tokens.dtype), tokens)
        if self.latent_norm is not None:
            loc = self.latent_norm(loc)
        loc = loc.to(tokens.dtype)
        if self.broadcast_proj is not None:
            tokens = tokens + self.broadcast_proj(loc.flatten(1))[:, None]
        latents = self.latent_proj(loc) + self.slot_embed
        x = self.transformer(torch.cat([latents, tokens], dim=1))[:, self.num_latents :]
        return unpatchify(self.to_pixels(x), self.patch_size, self.tokenizer.grid)
