"""TensorDict wrappers that encode and decode the pairs of an equal-gap triplet batch.

``TensorDictSequential(TripletEncoder(encoder), TripletDecoder(decoder))`` turns a triplet batch
(``pixels`` ``[B, 3, C, H, W]``) into the posteriors of the four pairs and the reconstructions of
the three forward pairs, under the keys of :mod:`dlam.keys`; the loss modules of
:mod:`dlam.objectives` read those keys.
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase
from tensordict.utils import NestedKey

from dlam.keys import (
    FORWARD_PAIRS,
    PAIR_FRAMES,
    PAIRS,
    PIXELS_KEY,
    code_key,
    loc_key,
    log_var_key,
    recon_key,
    vq_loss_key,
)
from dlam.modules.decoder import SourceConditionedDecoder
from dlam.modules.encoder import TransitionEncoder
from dlam.modules.tokenizer import frames_to_float

__all__ = ["TripletDecoder", "TripletEncoder", "check_frames"]


def check_frames(
    frames: torch.Tensor,
    *,
    key: NestedKey = PIXELS_KEY,
    num_frames: int | None = 3,
    channels: int = 3,
    image_size: int | None = None,
) -> torch.Tensor:
    """Validate a frame stack and return it as float in [0, 1].

    Args:
        frames: ``[B, T, C, H, W]``, uint8 in [0, 255] or float in [0, 1].

    Keyword Args:
        key: the key the frames came from (named in errors).
        num_frames: the required T, or ``None`` for any.
        channels: the required C.
        image_size: the required H = W, or ``None`` for any.

    Raises:
        ValueError: wrong rank, frame count, channel order or size; NaN/Inf; values outside [0, 1].
    """
    expected = f"[B, {num_frames if num_frames is not None else 'T'}, {channels}, H, W]"
    if frames.ndim != 5:
        raise ValueError(f"{key!r} has shape {tuple(frames.shape)}; expected {expected}")
    if num_frames is not None and frames.shape[1] != num_frames:
        raise ValueError(
            f"{key!r} holds {frames.shape[1]} frames per example (shape {tuple(frames.shape)}); "
            f"expected {num_frames}: {expected}"
        )
    if frames.shape[2] != channels:
        hint = (
            " (channels-last? permute to [B, T, C, H, W])" if frames.shape[-1] == channels else ""
        )
        raise ValueError(
            f"{key!r} has {frames.shape[2]} channels in dim 2 (shape {tuple(frames.shape)}); "
            f"expected {expected}{hint}"
        )
    if image_size is not None and frames.shape[-2:] != (image_size, image_size):
        raise ValueError(
            f"{key!r} frames are {tuple(frames.shape[-2:])}; the model expects "
            f"({image_size}, {image_size})"
        )
    if frames.dtype == torch.uint8:
        return frames_to_float(frames)
    if not frames.is_floating_point():
        raise ValueError(f"{key!r} has dtype {frames.dtype}; expected uint8 or a float dtype")
    if not torch.isfinite(frames).all():
        raise ValueError(f"{key!r} contains NaN or Inf values")
    lo, hi = frames.aminmax()
    if lo < 0 or hi > 1:
        raise ValueError(
            f"float {key!r} must lie in [0, 1]; found values in [{lo.item():.3g}, {hi.item():.3g}]"
        )
    return frames


class TripletEncoder(TensorDictModuleBase):
    """Encodes the four pairs ab, bc, ac, ba of a triplet batch in one encoder pass.

    Args:
        encoder (TransitionEncoder): the transition encoder F_φ.

    Keyword Args:
        pixels_key (NestedKey): where the triplet frames are. Defaults to ``"pixels"``.
        pairs (sequence of str): which pairs to encode. Defaults to all four.

    Keys:
        - in: ``pixels`` ``[B, 3, C, H, W]`` (uint8 or float in [0, 1]).
        - out: ``("latent", p, "loc")``, ``("latent", p, "log_var")`` ``[B, K, d]`` float32 per
          pair; with a quantizer also ``("latent", p, "code")`` ``[B, K]`` and
          ``("latent", p, "vq_loss")`` ``[B]``.
    """

    def __init__(
        self,
        encoder: TransitionEncoder,
        *,
        pixels_key: NestedKey = PIXELS_KEY,
        pairs: Sequence[str] = PAIRS,
    ) -> None:
        super().__init__()
        unknown = [p for p in pairs if p not in PAIR_FRAMES]
        if unknown:
            raise ValueError(f"unknown pairs {unknown}; expected a subset of {list(PAIR_FRAMES)}")
        self.encoder = encoder
        self.pixels_key = pixels_key
        self.pairs = tuple(pairs)
        self.in_keys = [pixels_key]
        out_keys: list[NestedKey] = []
        for pair in self.pairs:
            out_keys += [loc_key(pair), log_var_key(pair)]
            if encoder.quantizer is not None:
                out_keys += [code_key(pair), vq_loss_key(pair)]
        self.out_keys = out_keys

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        image_size = self.encoder.encoder.tokenizer.image_size
        channels = self.encoder.encoder.channels
        frames = check_frames(
            tensordict.get(self.pixels_key),
            key=self.pixels_key,
            channels=channels,
            image_size=image_size,
        )
        out = self.encoder.encode_pairs(frames, [PAIR_FRAMES[p] for p in self.pairs])
        for i, pair in enumerate(self.pairs):
            tensordict.set(loc_key(pair), out.loc[i])
            tensordict.set(log_var_key(pair), out.log_var[i])
            if out.codes is not None:
                tensordict.set(code_key(pair), out.codes[i])
                tensordict.set(vq_loss_key(pair), out.vq_loss[i])
        return tensordict


class TripletDecoder(TensorDictModuleBase):
    """Reconstructs the targets of the forward pairs ab, bc, ac from their sources and means.

    Args:
        decoder (SourceConditionedDecoder): the decoder.

    Keyword Args:
        pixels_key (NestedKey): where the triplet frames are. Defaults to ``"pixels"``.
        pairs (sequence of str): which forward pairs to decode. Defaults to ab, bc, ac.

    Keys:
        - in: ``pixels`` ``[B, 3, C, H, W]``, ``("latent", p, "loc")`` ``[B, K, d]``.
        - out: ``("recon", p)`` ``[B, C, H, W]``.
    """

    def __init__(
        self,
        decoder: SourceConditionedDecoder,
        *,
        pixels_key: NestedKey = PIXELS_KEY,
        pairs: Sequence[str] = FORWARD_PAIRS,
    ) -> None:
        super().__init__()
        unknown = [p for p in pairs if p not in PAIR_FRAMES]
        if unknown:
            raise ValueError(f"unknown pairs {unknown}; expected a subset of {list(PAIR_FRAMES)}")
        self.decoder = decoder
        self.pixels_key = pixels_key
        self.pairs = tuple(pairs)
        self.in_keys = [pixels_key, *(loc_key(p) for p in self.pairs)]
        self.out_keys = [recon_key(p) for p in self.pairs]

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        frames = frames_to_float(tensordict.get(self.pixels_key))
        sources = torch.cat([frames[:, PAIR_FRAMES[p][0]] for p in self.pairs])
        locs = torch.cat([tensordict.get(loc_key(p)) for p in self.pairs])
        recon = self.decoder(sources, locs).chunk(len(self.pairs))
        for pair, value in zip(self.pairs, recon, strict=True):
            tensordict.set(recon_key(pair), value)
        return tensordict
