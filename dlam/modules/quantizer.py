"""Vector quantizer for the VQ variant of the ``lam`` baseline (Genie / LAPA / UniVLA style)."""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

__all__ = ["VectorQuantizer"]


class VectorQuantizer(nn.Module):
    """Nearest-code quantization with a straight-through gradient (VQ-VAE).

    The loss per example is ``‖sg[z] − e‖² + β ‖z − sg[e]‖²`` averaged over tokens and dims
    (codebook term plus commitment term).

    Args:
        num_codes (int): codebook size.
        dim (int): code width (the token width d).

    Keyword Args:
        beta (float): commitment weight. Defaults to 0.25.

    Shape:
        - z: ``[B, K, d]``.
        - returns ``(z_q, codes, loss)``: ``z_q`` ``[B, K, d]`` (forward value = code, gradient =
          identity to ``z``), ``codes`` int64 ``[B, K]``, ``loss`` ``[B]``.
    """

    def __init__(self, num_codes: int, dim: int, *, beta: float = 0.25) -> None:
        super().__init__()
        if num_codes < 2:
            raise ValueError(f"num_codes must be at least 2, got {num_codes}")
        self.beta = beta
        self.codebook = nn.Embedding(num_codes, dim)
        nn.init.uniform_(self.codebook.weight, -1.0 / num_codes, 1.0 / num_codes)

    @property
    def num_codes(self) -> int:
        return self.codebook.num_embeddings

    def forward(self, z: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        z = z.float()
        weight = self.codebook.weight.float()
        flat = z.reshape(-1, z.shape[-1])
        distances = (
            flat.pow(2).sum(-1, keepdim=True) - 2 * flat @ weight.t() + weight.pow(2).sum(-1)
        )
        codes = distances.argmin(-1).view(z.shape[:-1])
        quantized = F.embedding(codes, weight)
        codebook_loss = (quantized - z.detach()).pow(2).flatten(1).mean(-1)
        commitment = (z - quantized.detach()).pow(2).flatten(1).mean(-1)
        z_q = z + (quantized - z).detach()
        return z_q, codes, codebook_loss + self.beta * commitment

    @staticmethod
    def perplexity(codes: torch.Tensor, num_codes: int) -> torch.Tensor:
        """exp(entropy) of the empirical code distribution: 1 (one code) … ``num_codes``."""
        probs = torch.bincount(codes.flatten(), minlength=num_codes).float()
        probs = probs / probs.sum().clamp_min(1)
        return torch.exp(-(probs * probs.clamp_min(1e-12).log()).sum())
