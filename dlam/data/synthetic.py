"""Procedural sprite video with a known transition, for tests and the controlled benchmark.

Each episode shows square sprites on a fixed smooth random background. The *agent* sprite (the
first one) moves with a constant velocity and bounces off the walls, so its displacement between any
two frames is known exactly; optional distractor sprites move independently and can occlude it.

:func:`make_uncertain_translation_video` is the panning video with a known per-episode
uncertainty level (the ground truth that a learned σ can be ranked against).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import torch
import torch.nn.functional as F
from tensordict import TensorDict

from dlam.keys import EPISODE_KEY, GAP_KEY, INDEX_KEY, PIXELS_KEY

#: The per-window (per-triplet) ground-truth uncertainty of videos with a known level.
TRUE_UNCERTAINTY_KEY = "true_uncertainty"

__all__ = [
    "DEFAULT_NOISE_LEVELS",
    "SYNTHETIC_VIDEOS",
    "TRUE_UNCERTAINTY_KEY",
    "UNCERTAIN_VIDEOS",
    "SpriteVideo",
    "make_sprite_video",
    "make_translation_video",
    "make_uncertain_translation_video",
    "make_video",
    "sample_sprite_triplets",
]

#: Video kinds with a known per-episode uncertainty level → what the level perturbs
#: (see :func:`make_uncertain_translation_video`).
UNCERTAIN_VIDEOS = {"jittered_translation": "motion", "pixel_noise_translation": "pixels"}

#: Default levels: motion jitter in px/frame, pixel noise as a standard deviation in [0, 1] units.
DEFAULT_NOISE_LEVELS = {"motion": (0.0, 0.5, 1.0, 2.0), "pixels": (0.0, 0.05, 0.1, 0.2)}

#: Every video kind :func:`make_video` renders.
SYNTHETIC_VIDEOS = ("sprites", "translation", *UNCERTAIN_VIDEOS)


@dataclass
class SpriteVideo:
    """A batch of synthetic episodes.

    Attributes:
        frames: uint8 ``[E, T, 3, H, W]``.
        positions: float ``[E, T, S, 2]`` top-left (row, col) of each sprite; sprite 0 is the agent.
        noise_level: float ``[E]``, each episode's known uncertainty level, or ``None`` for videos
            without one; what it perturbs is ``noise_kind``.
        noise_kind: ``"motion"`` or ``"pixels"`` (see :func:`make_uncertain_translation_video`),
            or ``None``.
    """

    frames: torch.Tensor
    positions: torch.Tensor
    noise_level: torch.Tensor | None = None
    noise_kind: str | None = None

    @property
    def num_episodes(self) -> int:
        return self.frames.shape[0]

    @property
    def length(self) -> int:
        return self.frames.shape[1]

    def true_uncertainty(self, episode: torch.Tensor, gap: int) -> torch.Tensor:
        """The ground-truth uncertainty of ``gap``-frame transitions of ``episode`` (float).

        ``"motion"``: ``s_e √gap``, the per-axis standard deviation of the displacement over
        ``gap`` frames around the episode's mean motion ``gap · v_e`` (before integer rounding and
        away from bounces). ``"pixels"``: ``s_e``, the standard deviation of the per-pixel noise
        of both frames of the pair. Raises ``ValueError`` for a video without a level.
        """
        if self.noise_level is None:
            raise ValueError("this video has no known uncertainty level")
        level = self.noise_level[episode]
        return level * gap**0.5 if self.noise_kind == "motion" else level.clone()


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
    texture, start, velocity, upper = _pan_setup(
        num_episodes, image_size, max_speed, texture_scale, gen
    )
    t = torch.arange(length, dtype=torch.float32).view(1, length, 1, 1)
    positions = _reflect(start + velocity * t, upper).round()
    frames = _pan(texture, positions, image_size)
    return SpriteVideo((frames * 255).round().to(torch.uint8), positions)


def _pan_setup(
    num_episodes: int, image_size: int, max_speed: float, texture_scale: int, gen: torch.Generator
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, float]:
    """``(texture, start, velocity, upper)`` of the panning video, drawn in this order."""
    side = 2 * image_size
    coarse = torch.rand(num_episodes, 3, texture_scale, texture_scale, generator=gen)
    texture = F.interpolate(coarse, size=(side, side), mode="bicubic").clamp(0, 1)
    upper = float(side - image_size)
    start = torch.rand(num_episodes, 1, 1, 2, generator=gen) * upper
    velocity = (torch.rand(num_episodes, 1, 1, 2, generator=gen) * 2 - 1) * max_speed
    return texture, start, velocity, upper


def _pan(texture: torch.Tensor, positions: torch.Tensor, image_size: int) -> torch.Tensor:
    """Float ``[E, T, 3, H, W]`` crops of ``texture`` at the integer ``positions``."""
    offsets = torch.arange(image_size)
    rows = (positions[..., 0, 0, None] + offsets).long()  # [E, T, H]
    cols = (positions[..., 0, 1, None] + offsets).long()  # [E, T, W]
    ep = torch.arange(texture.shape[0]).view(-1, 1, 1, 1)
    channel = torch.arange(3).view(1, 1, 3, 1, 1)
    return texture[ep[..., None], channel, rows[:, :, None, :, None], cols[:, :, None, None, :]]


def make_uncertain_translation_video(
    num_episodes: int,
    length: int,
    *,
    noise: str = "motion",
    noise_levels: Sequence[float] | None = None,
    image_size: int = 64,
    max_speed: float = 2.0,
    texture_scale: int = 8,
    seed: int = 0,
) -> SpriteVideo:
    """The panning video of :func:`make_translation_video` with a known per-episode uncertainty.

    Each episode gets one level ``s_e`` from ``noise_levels`` (balanced: the levels are dealt in
    turn, then shuffled over the episodes), independent of its texture and velocity ``v_e``. The
    texture, start and velocity are drawn exactly as in :func:`make_translation_video` of the same
    seed, so an episode of level 0 is the same as there.

    ``noise="motion"`` (``data.video=jittered_translation``): the per-frame displacement is
    ``v_e + s_e ε_t`` with ``ε_t`` standard normal per frame and axis (positions rounded to
    integer pixels and folded at the texture's borders). The displacement over a gap of ``k``
    frames is ``k v_e + s_e √k ε``: its **true uncertainty** is ``s_e √k``, the spread of the
    transition around the episode's mean motion, i.e. how unpredictable the next ``k`` frames are
    from the episode's context. The pair itself is not ambiguous: both frames are clean, so a pair
    shows its own displacement exactly, and the texture says nothing about ``s_e``. A σ computed
    from one pair can only track ``s_e`` through how large the displacement is (larger levels
    give more large displacements), so this is a test of whether σ encodes the *unpredictability*
    of a transition, which the pair alone barely identifies: a rank correlation near 0 is what a
    pair encoder should be expected to reach, and a positive one that follows ``|displacement|``
    is that confound, not calibration.

    ``noise="pixels"`` (``data.video=pixel_noise_translation``): the motion is the clean constant
    velocity, and every frame of the episode gets i.i.d. Gaussian pixel noise of standard
    deviation ``s_e`` (in [0, 1] intensity units, added before clipping and 8-bit rounding). The
    **true uncertainty** is ``s_e``: the observation noise of both frames of a pair, which is
    visible in the pair and makes the displacement (the shift that aligns the two frames) less
    certain from it, the better-posed case for a posterior σ. Neither objective term rewards
    σ for it by construction: the reconstruction reads only the mean, and the prior pulls σ to 1.

    Args:
        num_episodes: E.
        length: T frames per episode.

    Keyword Args:
        noise: ``"motion"`` or ``"pixels"``.
        noise_levels: the levels ``s_e`` are drawn from (px/frame for motion, intensity standard
            deviation for pixels); defaults to :data:`DEFAULT_NOISE_LEVELS`.
        image_size, max_speed, texture_scale: as in :func:`make_translation_video`.
        seed: generator seed.

    Returns:
        A :class:`SpriteVideo` with ``noise_level`` ``[E]`` and ``noise_kind`` set; its
        :meth:`SpriteVideo.true_uncertainty` gives a window's ground truth.
    """
    if noise not in DEFAULT_NOISE_LEVELS:
        raise ValueError(f"noise={noise!r}; expected one of {sorted(DEFAULT_NOISE_LEVELS)}")
    levels = torch.tensor(
        [float(v) for v in (DEFAULT_NOISE_LEVELS[noise] if noise_levels is None else noise_levels)]
    )
    if levels.numel() == 0 or bool((levels < 0).any()):
        raise ValueError(f"noise_levels must be non-empty and non-negative, got {levels.tolist()}")
    gen = torch.Generator().manual_seed(seed)
    texture, start, velocity, upper = _pan_setup(
        num_episodes, image_size, max_speed, texture_scale, gen
    )
    dealt = torch.arange(num_episodes) % levels.numel()
    level = levels[dealt[torch.randperm(num_episodes, generator=gen)]]
    t = torch.arange(length, dtype=torch.float32).view(1, length, 1, 1)
    path = start + velocity * t
    if noise == "motion":
        steps = torch.randn(num_episodes, length - 1, 1, 2, generator=gen)
        walk = F.pad(steps.cumsum(1), (0, 0, 0, 0, 1, 0))  # [E, T, 1, 2], 0 at t = 0
        path = path + level.view(-1, 1, 1, 1) * walk
    positions = _reflect(path, upper).round()
    frames = _pan(texture, positions, image_size)
    if noise == "pixels":
        scale = level.view(-1, 1, 1, 1, 1)
        frames = (frames + scale * torch.randn(frames.shape, generator=gen)).clamp(0, 1)
    frames = (frames * 255).round().to(torch.uint8)
    return SpriteVideo(frames, positions, noise_level=level, noise_kind=noise)


def make_video(
    kind: str,
    num_episodes: int,
    length: int,
    *,
    image_size: int = 64,
    max_speed: float = 2.0,
    seed: int = 0,
    sprite_size: int = 12,
    num_distractors: int = 0,
    textured_background: bool = True,
    noise_levels: Sequence[float] | None = None,
) -> SpriteVideo:
    """The synthetic video of kind ``kind`` (one of :data:`SYNTHETIC_VIDEOS`): ``"sprites"``
    (:func:`make_sprite_video`; the sprite options apply to it only), ``"translation"``
    (:func:`make_translation_video`), or a kind of :data:`UNCERTAIN_VIDEOS`
    (:func:`make_uncertain_translation_video` with that noise and ``noise_levels``).

    Raises:
        ValueError: an unknown kind.
    """
    common = {"image_size": image_size, "max_speed": max_speed, "seed": seed}
    if kind == "sprites":
        return make_sprite_video(
            num_episodes,
            length,
            sprite_size=sprite_size,
            num_distractors=num_distractors,
            textured_background=textured_background,
            **common,
        )
    if kind == "translation":
        return make_translation_video(num_episodes, length, **common)
    if kind in UNCERTAIN_VIDEOS:
        noise = UNCERTAIN_VIDEOS[kind]
        levels = None if noise_levels is None else [float(v) for v in noise_levels]
        return make_uncertain_translation_video(
            num_episodes, length, noise=noise, noise_levels=levels, **common
        )
    raise ValueError(f"video={kind!r}; expected one of {list(SYNTHETIC_VIDEOS)}")


def sample_sprite_triplets(
    video: SpriteVideo, batch_size: int, gap: int, *, generator: torch.Generator | None = None
) -> TensorDict:
    """Draw equal-gap triplets from a :class:`SpriteVideo`.

    Returns a TensorDict ``[B]`` with ``pixels`` uint8 ``[B, 3, 3, H, W]``, ``episode``,
    ``frame_index``, ``gap`` and ``displacement`` float ``[B, 2, 2]``: the agent's (row, col)
    motion over a→b and b→c; and, for a video with a known level, ``true_uncertainty`` float
    ``[B]`` (:meth:`SpriteVideo.true_uncertainty` of the k-gap transitions).
    """
    if 2 * gap >= video.length:
        raise ValueError(f"episodes of {video.length} frames are too short for gap {gap}")
    episode = torch.randint(video.num_episodes, (batch_size,), generator=generator)
    index = torch.randint(video.length - 2 * gap, (batch_size,), generator=generator)
    steps = index[:, None] + gap * torch.arange(3)
    pixels = video.frames[episode[:, None], steps]
    agent = video.positions[episode[:, None], steps, 0]  # [B, 3, 2]
    out = TensorDict(
        {
            PIXELS_KEY: pixels,
            EPISODE_KEY: episode,
            INDEX_KEY: index,
            GAP_KEY: torch.full((batch_size,), gap),
            "displacement": agent[:, 1:] - agent[:, :-1],
        },
        [batch_size],
    )
    if video.noise_level is not None:
        out.set(TRUE_UNCERTAINTY_KEY, video.true_uncertainty(episode, gap))
    return out
