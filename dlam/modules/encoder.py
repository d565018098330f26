"""Relational transition encoder: a frame pair to K transition tokens."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import torch
from torch import nn

from dlam.modules.gaussian import GaussianHead
from dlam.modules.quantizer import VectorQuantizer
from dlam.modules.tokenizer import PatchTokenizer, StemKind
from dlam.modules.transformer import AttentionImpl, Transformer

__all__ = ["RelationalEncoder", "TransitionEncoder", "TransitionOutput"]

_FUSIONS = ("late", "early")


class RelationalEncoder(nn.Module):
    """A Transformer over both frames' patch tokens plus K learnable query tokens.

    With ``fusion="late"`` each frame is tokenized once (shared tokenizer) and tagged with a
    source/target embedding, so the sequence holds ``2N + K`` tokens. With ``fusion="early"`` the
    two frames are stacked channel-wise before patchifying, so each of the ``N`` tokens already
    holds the same patch of both frames (local change is visible inside one token) and the
    sequence is half as long. The K query outputs are mapped to a mean and a raw log-variance.

    Args:
        image_size, patch_size, width, depth, num_heads: sizes of the tokenizer and Transformer.
        num_latents (int): K, the number of transition tokens.
        latent_dim (int): d, the token width.

    Keyword Args:
        channels (int): image channels. Defaults to 3.
        mlp_ratio (float): MLP width ratio. Defaults to 4.
        stem (str): tokenizer stem, ``"patch"`` or ``"conv"``. Defaults to ``"patch"``.
        attn_impl (str): ``"math"`` or ``"sdpa"``. Defaults to ``"math"``.
        fusion (str): ``"late"`` or ``"early"``. Defaults to ``"late"``.
        log_var_init (float, optional): start the raw log-variance at this value for every input:
            the log-variance half of the output layer gets this bias and a zero weight (the mean
            half keeps its default initialisation, and no random numbers are drawn, so every other
            parameter is as without it). ``None`` keeps the default initialisation of the whole
            layer. Defaults to ``None``.

    Shape:
        - :meth:`forward`: source, target float ``[B, C, H, W]`` in [0, 1] → loc, raw_log_var
          ``[B, K, d]``.
        - :meth:`encode_pairs`: frames ``[B, T, C, H, W]`` and P (source, target) index pairs →
          loc, raw_log_var ``[P, B, K, d]``, each frame tokenized once.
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
        fusion: str = "late",
        log_var_init: float | None = None,
    ) -> None:
        super().__init__()
        if fusion not in _FUSIONS:
            raise ValueError(f"fusion={fusion!r}; expected one of {_FUSIONS}")
        self.num_latents = num_latents
        self.latent_dim = latent_dim
        self.fusion = fusion
        self.channels = channels
        self.tokenizer = PatchTokenizer(
            image_size,
            patch_size,
            width,
            channels=2 * channels if fusion == "early" else channels,
            stem=stem,
        )
        self.frame_embed = nn.Parameter(torch.randn(2, 1, width) * 0.02)
        self.queries = nn.Parameter(torch.randn(num_latents, width) * 0.02)
        self.transformer = Transformer(
            width, depth, num_heads, mlp_ratio=mlp_ratio, attn_impl=attn_impl
        )
        self.out = nn.Linear(width, 2 * latent_dim)
        if log_var_init is not None:
            with torch.no_grad():
                self.out.weight[latent_dim:].zero_()
                self.out.bias[latent_dim:].fill_(float(log_var_init))

    def _encode_tokens(self, *frame_tokens: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        batch = frame_tokens[0].shape[0]
        queries = self.queries.expand(batch, -1, -1).to(frame_tokens[0].dtype)
        if self.fusion == "late":
            source_tokens, target_tokens = frame_tokens
            frame_tokens = (
                source_tokens + self.frame_embed[0],
                target_tokens + self.frame_embed[1],
            )
        x = self.transformer(torch.cat([queries, *frame_tokens], 1))[:, : self.num_latents]
        loc, raw_log_var = self.out(x).chunk(2, dim=-1)
        return loc, raw_log_var

    def forward(
        self, source: torch.Tensor, target: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor]:
        if self.fusion == "early":
            return self._encode_tokens(self.tokenizer(torch.cat([source, target], 1)))
        return self._encode_tokens(self.tokenizer(source), self.tokenizer(target))

    def encode_pairs(
        self, frames: torch.Tensor, pairs: Sequence[tuple[int, int]]
    ) -> tuple[torch.Tensor, torch.Tensor]:
        batch, num_frames = frames.shape[:2]
        src = torch.tensor([i for i, _ in pairs], device=frames.device)
        tgt = torch.tensor([j for _, j in pairs], device=frames.device)
        if self.fusion == "early":
            # [B, P, 2C, H, W] -> [P * B, 2C, H, W]: one pass over all pairs.
            stacked = torch.cat([frames[:, src], frames[:, tgt]], dim=2)
            loc, raw_log_var = self.forward_stacked(stacked.transpose(0, 1).flatten(0, 1))
        else:
            tokens = self.tokenizer(frames.flatten(0, 1)).unflatten(0, (batch, num_frames))
            # [B, P, N, w] -> [P * B, N, w]: each frame tokenized once, one pass over all pairs.
            source_tokens = tokens[:, src].transpose(0, 1).flatten(0, 1)
            target_tokens = tokens[:, tgt].transpose(0, 1).flatten(0, 1)
            loc, raw_log_var = self._encode_tokens(source_tokens, target_tokens)
        shape = (len(pairs), batch, self.num_latents, self.latent_dim)
        return loc.view(shape), raw_log_var.view(shape)

    def forward_stacked(self, pairs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Early fusion on channel-stacked pairs ``[B, 2C, H, W]`` → ``[B, K, d]`` twice."""
        return self._encode_tokens(self.tokenizer(pairs))


@dataclass
class TransitionOutput:
    """What :class:`TransitionEncoder` returns for a set of pairs.

    Attributes:
        loc: posterior mean (or point embedding) ``[..., K, d]``, float32.
        log_var: clipped log-variance ``[..., K, d]`` (zeros for point and fixed-σ heads).
        codes: VQ code indices ``[..., K]`` when quantizing, else ``None``.
        vq_loss: per-example VQ loss ``[...]`` when quantizing, else ``None``.
    """

    loc: torch.Tensor
    log_var: torch.Tensor
    codes: torch.Tensor | None = None
    vq_loss: torch.Tensor | None = None


class TransitionEncoder(nn.Module):
    """The full transition encoder F_φ: relational encoder, Gaussian head, optional quantizer.

    This is what transfer freezes: ``loc, log_var = encoder(source, target)``.

    Args:
        encoder (RelationalEncoder): the relational Transformer.
        head (GaussianHead): the log-variance clip / mode.

    Keyword Args:
        quantizer (VectorQuantizer, optional): quantize the means (VQ ``lam`` baseline).

    Shape:
        - :meth:`forward`: source, target ``[B, C, H, W]`` → loc, log_var ``[B, K, d]``.
        - :meth:`encode_pairs`: frames ``[B, T, C, H, W]`` → :class:`TransitionOutput` with
          ``[P, B, K, d]`` tensors.
    """

    def __init__(
        self,
        encoder: RelationalEncoder,
        head: GaussianHead,
        *,
        quantizer: VectorQuantizer | None = None,
    ) -> None:
        super().__init__()
        self.encoder = encoder
        self.head = head
        self.quantizer = quantizer

    @property
    def num_latents(self) -> int:
        return self.encoder.num_latents

    @property
    def latent_dim(self) -> int:
        return self.encoder.latent_dim

    def _finish(self, loc: torch.Tensor, raw_log_var: torch.Tensor) -> TransitionOutput:
        loc, log_var = self.head(loc, raw_log_var)
        if self.quantizer is None:
            return TransitionOutput(loc, log_var)
        shape = loc.shape
        z_q, codes, vq_loss = self.quantizer(loc.reshape(-1, *shape[-2:]))
        return TransitionOutput(
            z_q.view(shape), log_var, codes.view(shape[:-1]), vq_loss.view(shape[:-2])
        )

    def forward(
        self, source: torch.Tensor, target: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor]:
        out = self._finish(*self.encoder(source, target))
        return out.loc, out.log_var

    def encode_pairs(
        self, frames: torch.Tensor, pairs: Sequence[tuple[int, int]]
    ) -> TransitionOutput:
        return self._finish(*self.encoder.encode_pairs(frames, pairs))
