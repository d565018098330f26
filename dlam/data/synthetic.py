"""Procedural sprite video with a known transition, for tests and the controlled benchmark.

Each episode shows square sprites on a fixed smooth random background. The *agent* sprite (the
first one) moves with a constant velocity and bounces off the walls, so its displacement between any
two frames is known exactly; optional distractor sprites move independently and can occlude it.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
import torch.nn.functional as F
from tensordict import TensorDict

from dlam.keys import EPISODE_KEY, GAP_KEY, INDEX_KEY, PIXELS_KEY

__all__ = ["SpriteVideo", "make_sprite_video", "make_translation_video", "sample_sprite_triplets"]


@dataclass
class SpriteVideo:
    """A batch of synthetic episodes.

    Attributes:
        frames: uint8 ``[E, T, 3, H, W]``.
        positions: float ``[E, T, S, 2]`` top-left (row, col) of each sprite; sprite 0 is the agent.
    """

    frames: torch.Tensor
    positions: torch.Tensor

    @property
    def num_episodes(self) -> int:
        return self.frames.shape[0]

    @property
    def length(self) -> int:
        return self.frames.shape[1]


def _reflect(x: torch.Tensor, upper: float) -> torch.Tensor:
    """Fold positions into ``[0, upper]`` as a bouncing ball would."""
    period = 2 * upper
    x = torch.remainder(x, period)
    return torch.where(x > upper, period - x, x)


def make_sprite_video(
    num_episodes: int,
    length: int,
    *,
    image_size: int = 64,
    sprite_size: int = 12,
    num_distractors: int = 0,
    max_speed: float = 2.0,
    textured_background: bool = True,
    seed: int = 0,
) -> SpriteVideo:
    """Render ``num_episodes`` episodes of ``length`` frames.

    Args:
        num_episodes: E.
        length: T frames per episode.

    Keyword Args:
        image_size: frame side.
        sprite_size: sprite side in pixels.
        num_distractors: sprites besides the agent, drawn on top of it (occlusion).
        max_speed: the agent's speed per axis is uniform in ``[-max_speed, max_speed]`` px/frame.
        textured_background: a smooth random background per episode instead of a flat grey.
        seed: generator seed; the same seed gives the same video.
    """
    if sprite_size >= image_size:
        raise ValueError(f"sprite_size={sprite_size} must be smaller than image_size={image_size}")
    gen = torch.Generator().manual_seed(seed)
    num_sprites = 1 + num_distractors
    upper = float(image_size - sprite_size)
    start = torch.rand(num_episodes, 1, num_sprites, 2, generator=gen) * upper
    velocity = (torch.rand(num_episodes, 1, num_sprites, 2, generator=gen) * 2 - 1) * max_speed
    t = torch.arange(length, dtype=torch.float32).view(1, length, 1, 1)
    positions = _reflect(start + velocity * t, upper)

    if textured_background:
        coarse = torch.rand(num_episodes, 3, 4, 4, generator=gen)
        background = F.interpolate(coarse, size=(image_size, image_size), mode="bicubic")
        background = background.clamp(0, 1) * 0.6 + 0.2
    else:
        background = torch.full((num_episodes, 3, image_size, image_size), 0.5)
    colors = torch.rand(num_episodes, num_sprites, 3, generator=gen)
    colors[:, 0] = torch.tensor([1.0, 0.1, 0.1])  # the agent is always red

    frames = background[:, None].expand(-1, length, -1, -1, -1).clone()
    grid = torch.arange(image_size, dtype=torch.float32)
    top_left = positions.round()
    for s in range(num_sprites):
        rows = (grid >= top_left[..., s, 0, None]) & (
            grid < top_left[..., s, 0, None] + sprite_size
        )
        cols = (grid >= top_left[..., s, 1, None]) & (
            grid < top_left[..., s, 1, None] + sprite_size
        )
        mask = (rows[..., :, None] & cols[..., None, :])[:, :, None]  # [E, T, 1, H, W]
        frames = torch.where(mask, colors[:, None, s, :, None, None], frames)
    frames = (frames * 255).round().to(torch.uint8)
    return SpriteVideo(frames, positions)


def make_translation_video(
    num_episodes: int,
    length: int,
    *,
    image_size: int = 64,
    max_speed: float = 2.0,
    texture_scale: int = 8,
    seed: int = 0,
) -> SpriteVideo:
    """A camera panning over a smooth random texture: every pixel moves with a known shift.

    Frames are ``image_size`` crops of a ``2 * image_size`` texture whose top-left corner moves with
    a constant integer-rounded velocity and bounces off the texture's borders. Unlike the sprite
    video, copying the source frame explains almost nothing of the target, so a decoder has to use
    the latent from the first steps: it is the quick test of whether the losses train a latent.

    Args:
        num_episodes: E.
        length: T frames per episode.

    Keyword Args:
        image_size: frame side.
        max_speed: the speed per axis is uniform in ``[-max_speed, max_speed]`` px/frame.
        texture_scale: side of the coarse random grid the texture is upsampled from.
        seed: generator seed.

    Returns:
        A :class:`SpriteVideo` whose ``positions`` ``[E, T, 1, 2]`` are the crop offsets.
    """
    gen = torch.Generator().manual_seed(seed)
    side = 2 * image_size
    coarse = torch.rand(num_episodes, 3, texture_scale, texture_scale, generator=gen)
    texture = F.interpolate(coarse, size=(side, side), mode="bicubic").clamp(0, 1)
    upper = float(side - image_size)
    start = torch.rand(num_episodes, 1, 1, 2, generator=gen) * upper
    velocity = (torch.rand(num_episodes, 1, 1, 2, generator=gen) * 2 - 1) * max_speed
    t = torch.arange(length, dtype=torch.float32).view(1, length, 1, 1)
    positions = _reflect(start + velocity * t, upper).round()
    offsets = torch.arange(image_size)
    rows = (positions[..., 0, 0, None] + offsets).long()  # [E, T, H]
    cols = (positions[..., 0, 1, None] + offsets).long()  # [E, T, W]
    ep = torch.arange(num_episodes).view(-1, 1, 1, 1)
    channel = torch.arange(3).view(1, 1, 3, 1, 1)
    frames = texture[ep[..., None], channel, rows[:, :, None, :, None], cols[:, :, None, None, :]]
    return SpriteVideo((frames * 255).round().to(torch.uint8), positions)


def sample_sprite_triplets(
    video: SpriteVideo, batch_size: int, gap: int, *, generator: torch.Generator | None = None
) -> TensorDict:
    """Draw equal-gap triplets from a :class:`SpriteVideo`.

    Returns a TensorDict ``[B]`` with ``pixels`` uint8 ``[B, 3, 3, H, W]``, ``episode``,
    ``frame_index``, ``gap`` and ``displacement`` float ``[B, 2, 2]``: the agent's (row, col)
    motion over a→b and b→c.
    """
    if 2 * gap >= video.length:
        raise ValueError(f"episodes of {video.length} frames are too short for gap {gap}")
    episode = torch.randint(video.num_episodes, (batch_size,), generator=generator)
    index = torch.randint(video.length - 2 * gap, (batch_size,), generator=generator)
    steps = index[:, None] + gap * torch.arange(3)
    pixels = video.frames[episode[:, None], steps]
    agent = video.positions[episode[:, None], steps, 0]  # [B, 3, 2]
    return TensorDict(
        {
            PIXELS_KEY: pixels,
            EPISODE_KEY: episode,
            INDEX_KEY: index,
            GAP_KEY: torch.full((batch_size,), gap),
            "displacement": agent[:, 1:] - agent[:, :-1],
        },
        [batch_size],
    )
