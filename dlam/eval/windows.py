"""Synthetic evaluation windows from the procedural sprite video (known displacements).

On-disk datasets provide windows through ``dlam.data.sample_eval_windows``; this builds the same
layout from :func:`~dlam.data.synthetic.make_sprite_video` for tests and the controlled benchmark.
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from tensordict import TensorDict

from dlam.data.synthetic import TRUE_UNCERTAINTY_KEY, make_video
from dlam.keys import EPISODE_KEY, INDEX_KEY, PIXELS_KEY

__all__ = ["sprite_eval_windows"]


def sprite_eval_windows(
    num_windows: int,
    *,
    gap: int,
    num_segments: int,
    image_size: int = 64,
    sprite_size: int = 12,
    num_episodes: int = 32,
    episode_length: int | None = None,
    num_distractors: int = 0,
    seed: int = 1,
    video: str = "sprites",
    noise_levels: Sequence[float] | None = None,
) -> TensorDict:
    """Windows of ``num_segments`` k-gap segments from fresh synthetic episodes.

    Args:
        num_windows: W.

    Keyword Args:
        gap: k, frames per segment.
        num_segments: n; each window holds frames ``a, a + k, …, a + n k``.
        image_size, sprite_size, num_distractors: rendering, see ``make_sprite_video``.
        num_episodes: episodes rendered (windows are drawn from them at random).
        episode_length: frames per episode; defaults to ``n k + 1 + k``.
        seed: video and sampling seed; use one that pretraining did not see (default 1).
        video: ``"sprites"`` (:func:`make_sprite_video`) or ``"translation"``
            (:func:`make_translation_video`, a panning camera; ``sprite_size`` and
            ``num_distractors`` do not apply), or ``"jittered_translation"`` /
            ``"pixel_noise_translation"`` (:func:`make_uncertain_translation_video`, the panning
            camera with a known per-episode uncertainty level).
        noise_levels: the levels of the last two; ``None``: their defaults.

    Returns:
        TensorDict ``[W]``: ``pixels`` uint8 ``[W, n + 1, 3, H, W]``, ``episode`` and
        ``frame_index`` (:data:`~dlam.keys.INDEX_KEY`) int64 ``[W]``, ``displacement`` float
        ``[W, n, 2]`` (the agent's (row, col) motion over each segment) and, for the videos with
        a known level, ``true_uncertainty`` float ``[W]`` (the ground truth of the window's k-gap
        transitions, :meth:`~dlam.data.synthetic.SpriteVideo.true_uncertainty`).
    """
    span = gap * num_segments
    length = episode_length if episode_length is not None else span + 1 + gap
    if length < span + 1:
        raise ValueError(f"episodes of {length} frames are too short for {num_segments} x {gap}")
    frames = make_video(
        video,
        num_episodes,
        length,
        image_size=image_size,
        seed=seed,
        sprite_size=sprite_size,
        num_distractors=num_distractors,
        noise_levels=noise_levels,
    )
    gen = torch.Generator().manual_seed(seed)
    episode = torch.randint(num_episodes, (num_windows,), generator=gen)
    index = torch.randint(length - span, (num_windows,), generator=gen)
    steps = index[:, None] + gap * torch.arange(num_segments + 1)
    agent = frames.positions[episode[:, None], steps, 0]
    out = TensorDict(
        {
            PIXELS_KEY: frames.frames[episode[:, None], steps],
            EPISODE_KEY: episode,
            INDEX_KEY: index,
            "displacement": agent[:, 1:] - agent[:, :-1],
        },
        [num_windows],
    )
    if frames.noise_level is not None:
        out.set(TRUE_UNCERTAINTY_KEY, frames.true_uncertainty(episode, gap))
    return out
