"""Visual tokenizer: frames to a grid of patch tokens, and patch tokens back to frames."""

from __future__ import annotations

from typing import Literal

import torch
from torch import nn

__all__ = ["PatchTokenizer", "frames_to_float", "unpatchify"]

StemKind = Literal["patch", "conv"]


def frames_to_float(frames: torch.Tensor) -> torch.Tensor:
    """uint8 frames in [0, 255] to float32 in [0, 1]; float frames pass through unchanged."""
    if frames.dtype == torch.uint8:
        return frames.float().div_(255.0)
    return frames


def unpatchify(patches: torch.Tensor, patch_size: int, grid: tuple[int, int]) -> torch.Tensor:
    """Inverse of patchify.

    Shape:
        - patches: ``[B, gh * gw, C * p * p]`` with channel-major patch layout ``(C, p, p)``.
        - output: ``[B, C, gh * p, gw * p]``.
    """
    batch, _, dim = patches.shape
    gh, gw = grid
    channels = dim // (patch_size * patch_size)
    x = patches.view(batch, gh, gw, channels, patch_size, patch_size)
    return x.permute(0, 3, 1, 4, 2, 5).reshape(batch, channels, gh * patch_size, gw * patch_size)


class PatchTokenizer(nn.Module):
    """Turns a frame into ``(H / p) * (W / p)`` tokens with learned positional embeddings.

    ``stem="patch"`` is the ViT patchify + linear map (a strided convolution); ``stem="conv"`` puts
    a small stride-2 convolution stem in front of it, which helps at low resolution.

    Args:
        image_size (int): frame height and width (square frames).
        patch_size (int): patch side; must divide ``image_size``.
        width (int): token width.

    Keyword Args:
        channels (int): image channels. Defaults to 3.
        stem (str): ``"patch"`` or ``"conv"``. Defaults to ``"patch"``.

    Shape:
        - frames: float ``[B, C, H, W]`` in [0, 1].
        - output: ``[B, N, width]`` with ``N = (H / p) ** 2``.
    """

    def __init__(
        self,
        image_size: int,
        patch_size: int,
        width: int,
        *,
        channels: int = 3,
        stem: StemKind = "patch",
    ) -> None:
        super().__init__()
        if image_size % patch_size:
            raise ValueError(f"patch_size={patch_size} does not divide image_size={image_size}")
        self.image_size = image_size
        self.patch_size = patch_size
        self.channels = channels
        self.grid = (image_size // patch_size, image_size // patch_size)
        if stem == "patch":
            self.stem = nn.Conv2d(channels, width, kernel_size=patch_size, stride=patch_size)
        elif stem == "conv":
            if patch_size % 2:
                raise ValueError(f"stem='conv' needs an even patch_size, got {patch_size}")
            mid = max(width // 4, 32)
            self.stem = nn.Sequential(
                nn.Conv2d(channels, mid, kernel_size=3, stride=2, padding=1),
                nn.GELU(),
                nn.Conv2d(mid, width, kernel_size=patch_size // 2, stride=patch_size // 2),
            )
        else:
            raise ValueError(f"stem={stem!r}; expected 'patch' or 'conv'")
        self.pos_embed = nn.Parameter(torch.randn(1, self.num_tokens, width) * 0.02)

    @property
    def num_tokens(self) -> int:
        return self.grid[0] * self.grid[1]

    def forward(self, frames: torch.Tensor) -> torch.Tensor:
        x = self.stem(frames * 2.0 - 1.0)  # [B, width, gh, gw]
        tokens = x.flatten(2).transpose(1, 2)
        # keep the residual stream in the stem's (autocast) dtype: an fp32 stream doubles its memory
        # traffic and adds a cast before every linear layer
        return tokens + self.pos_embed.to(tokens.dtype)
