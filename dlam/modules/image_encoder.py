"""Image encoders of the policy: a current camera frame to a few conditioning tokens.

Two from-scratch choices (no pretrained weights exist offline):

- ``"cnn"``: four stride-2 convolutions (GroupNorm, GELU), a 16× downsampling, then a linear map
  of each cell of the feature grid to a token, plus learned positional embeddings.
- ``"patch"``: the project's :class:`~dlam.modules.PatchTokenizer` (ViT patchify + positions);
  the policy Transformer does the rest.
"""

from __future__ import annotations

from typing import Literal

import torch
from torch import nn

from dlam.modules.tokenizer import PatchTokenizer, frames_to_float

__all__ = ["IMAGE_ENCODERS", "ConvImageEncoder", "make_image_encoder"]

ImageEncoderKind = Literal["cnn", "patch"]
#: Valid ``kind`` values of :func:`make_image_encoder`.
IMAGE_ENCODERS: tuple[str, ...] = ("cnn", "patch")


class ConvImageEncoder(nn.Module):
    """A small from-scratch CNN: frames to ``(H / 16) * (W / 16)`` tokens.

    Args:
        image_size (int): frame height and width (square); must be divisible by 16.
        width (int): token width.

    Keyword Args:
        channels (int): base channel count (doubled at every stage, capped at ``width``).
            Defaults to 32.

    Shape:
        - frames: uint8 or float ``[B, 3, H, W]`` (float in [0, 1]).
        - output: ``[B, N, width]`` with ``N = (H / 16) ** 2``.
    """

    def __init__(self, image_size: int, width: int, *, channels: int = 32) -> None:
        super().__init__()
        if image_size % 16:
            raise ValueError(f"image_size={image_size} must be divisible by 16 for kind='cnn'")
        layers: list[nn.Module] = []
        c_in = 3
        for stage in range(4):
            c_out = min(channels * 2**stage, width)
            layers += [
                nn.Conv2d(c_in, c_out, kernel_size=3, stride=2, padding=1),
                nn.GroupNorm(min(8, c_out), c_out),
                nn.GELU(),
            ]
            c_in = c_out
        self.net = nn.Sequential(*layers)
        self.proj = nn.Linear(c_in, width)
        self.num_tokens = (image_size // 16) ** 2
        self.pos_embed = nn.Parameter(torch.randn(1, self.num_tokens, width) * 0.02)

    def forward(self, frames: torch.Tensor) -> torch.Tensor:
        x = self.net(frames_to_float(frames) * 2.0 - 1.0)  # [B, C, H/16, W/16]
        tokens = self.proj(x.flatten(2).transpose(1, 2))
        return tokens + self.pos_embed.to(tokens.dtype)


class _PatchImageEncoder(PatchTokenizer):
    """:class:`PatchTokenizer` that also accepts uint8 frames."""

    def forward(self, frames: torch.Tensor) -> torch.Tensor:
        return super().forward(frames_to_float(frames))


def make_image_encoder(
    kind: ImageEncoderKind, *, image_size: int, width: int, patch_size: int = 16
) -> nn.Module:
    """An image encoder ``frames [B, 3, H, W] -> tokens [B, N, width]`` with ``num_tokens``.

    Args:
        kind: ``"cnn"`` (:class:`ConvImageEncoder`) or ``"patch"`` (:class:`PatchTokenizer`).

    Keyword Args:
        image_size: frame side.
        width: token width.
        patch_size: patch side of ``"patch"``. Defaults to 16.

    Raises:
        ValueError: unknown kind (the message lists the choices).
    """
    if kind == "cnn":
        return ConvImageEncoder(image_size, width)
    if kind == "patch":
        return _PatchImageEncoder(image_size, patch_size, width)
    raise ValueError(f"image_encoder={kind!r}; expected one of {IMAGE_ENCODERS}")
