"""TensorDict wrappers that encode and decode the pairs of an equal-gap triplet batch.

``TensorDictSequential(TripletEncoder(encoder), TripletDecoder(decoder))`` turns a triplet batch
(``pixels`` ``[*B, 3, C, H, W]``) into the posteriors of the four pairs and the reconstructions of
the three forward pairs, under the keys of :mod:`dlam.keys` (or the ``in_keys`` / ``out_keys``
given); the loss modules of :mod:`dlam.objectives` read those keys. Any leading batch shape
``*B`` is flattened for the networks and restored on the outputs.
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

__all__ = ["TripletDecoder", "TripletEncoder", "check_frames", "encoder_out_keys"]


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


def _check_pairs(pairs: Sequence[str]) -> tuple[str, ...]:
    unknown = [p for p in pairs if p not in PAIR_FRAMES]
    if unknown:
        raise ValueError(f"unknown pairs {unknown}; expected a subset of {list(PAIR_FRAMES)}")
    return tuple(pairs)


def _check_key_count(kind: str, keys: Sequence[NestedKey], expected: list[NestedKey]) -> None:
    if len(keys) != len(expected):
        raise ValueError(
            f"{kind} must list {len(expected)} keys in the order of the defaults {expected}; "
            f"got {len(keys)}: {list(keys)}"
        )


def _flat_frames(frames: torch.Tensor, key: NestedKey) -> tuple[torch.Tensor, torch.Size]:
    """``[*B, T, C, H, W]`` → ``[N, T, C, H, W]`` (N = prod(B)) and ``B``."""
    if frames.ndim < 5:
        raise ValueError(f"{key!r} has shape {tuple(frames.shape)}; expected [*B, 3, C, H, W]")
    batch_shape = frames.shape[:-4]
    if len(batch_shape) == 1:
        return frames, batch_shape
    return frames.reshape(-1, *frames.shape[-4:]), batch_shape


def _get(tensordict: TensorDictBase, key: NestedKey, module: str) -> torch.Tensor:
    value = tensordict.get(key, default=None)
    if value is None:
        raise KeyError(f"{module} reads {key!r}, which the input does not hold")
    return value


def encoder_out_keys(pairs: Sequence[str], *, quantized: bool = False) -> list[NestedKey]:
    """The default out-keys of :class:`TripletEncoder`, in order: per pair ``loc``,
    ``log_var`` (and ``code``, ``vq_loss`` when ``quantized``)."""
    keys: list[NestedKey] = []
    for pair in pairs:
        keys += [loc_key(pair), log_var_key(pair)]
        if quantized:
            keys += [code_key(pair), vq_loss_key(pair)]
    return keys


class _TripletModule(TensorDictModuleBase):
    """The frames key of a triplet wrapper: ``in_keys[0]``."""

    in_keys: list[NestedKey]

    @property
    def pixels_key(self) -> NestedKey:
        """The frames key (``in_keys[0]``)."""
        return self.in_keys[0]

    @pixels_key.setter
    def pixels_key(self, key: NestedKey) -> None:
        self.in_keys = [key, *self.in_keys[1:]]


class TripletEncoder(_TripletModule):
    """Encodes the four pairs ab, bc, ac, ba of a triplet batch in one encoder pass.

    Args:
        encoder (TransitionEncoder): the transition encoder F_φ.

    Keyword Args:
        pixels_key (NestedKey): where the triplet frames are. Defaults to ``"pixels"``.
        pairs (sequence of str): which pairs to encode. Defaults to all four.
        out_keys (list of NestedKey, optional): where to write, in the order of
            :func:`encoder_out_keys` (per pair loc, log_var, and code, vq_loss when the encoder
            quantizes). Defaults to the keys of :mod:`dlam.keys`.

    Keys:
        - in: ``pixels`` ``[*B, 3, C, H, W]`` (uint8 or float in [0, 1]).
        - out: per pair ``loc``, ``log_var`` ``[*B, K, d]`` float32 (defaults
          ``("latent", p, "loc" | "log_var")``); with a quantizer also ``code`` ``[*B, K]`` and
          ``vq_loss`` ``[*B]``.
    """

    def __init__(
        self,
        encoder: TransitionEncoder,
        *,
        pixels_key: NestedKey = PIXELS_KEY,
        pairs: Sequence[str] = PAIRS,
        out_keys: Sequence[NestedKey] | None = None,
    ) -> None:
        super().__init__()
        self.encoder = encoder
        self.pairs = _check_pairs(pairs)
        self.in_keys = [pixels_key]
        default = encoder_out_keys(self.pairs, quantized=encoder.quantizer is not None)
        if out_keys is not None:
            _check_key_count("out_keys", out_keys, default)
        self.out_keys = list(out_keys) if out_keys is not None else default

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        image_size = self.encoder.encoder.tokenizer.image_size
        channels = self.encoder.encoder.channels
        pixels = _get(tensordict, self.pixels_key, "TripletEncoder")
        frames, batch_shape = _flat_frames(pixels, self.pixels_key)
        frames = check_frames(frames, key=self.pixels_key, channels=channels, image_size=image_size)
        out = self.encoder.encode_pairs(frames, [PAIR_FRAMES[p] for p in self.pairs])
        keys = iter(self.out_keys)
        for i in range(len(self.pairs)):
            values = [out.loc[i], out.log_var[i]]
            if out.codes is not None:
                values += [out.codes[i], out.vq_loss[i]]
            for value in values:
                if len(batch_shape) != 1:
                    value = value.unflatten(0, batch_shape)
                tensordict.set(next(keys), value)
        return tensordict


class TripletDecoder(_TripletModule):
    """Reconstructs the targets of the forward pairs ab, bc, ac from their sources and means.

    Args:
        decoder (SourceConditionedDecoder): the decoder.

    Keyword Args:
        pixels_key (NestedKey): where the triplet frames are. Defaults to ``"pixels"``.
        pairs (sequence of str): which forward pairs to decode. Defaults to ab, bc, ac.
        in_keys (list of NestedKey, optional): the frames key then each pair's mean key;
            defaults to ``[pixels_key, ("latent", p, "loc") for p in pairs]``.
        out_keys (list of NestedKey, optional): each pair's reconstruction key; defaults to
            ``[("recon", p) for p in pairs]``.

    Keys:
        - in: ``pixels`` ``[*B, 3, C, H, W]``, per pair ``loc`` ``[*B, K, d]``.
        - out: per pair ``recon`` ``[*B, C, H, W]``.
    """

    def __init__(
        self,
        decoder: SourceConditionedDecoder,
        *,
        pixels_key: NestedKey = PIXELS_KEY,
        pairs: Sequence[str] = FORWARD_PAIRS,
        in_keys: Sequence[NestedKey] | None = None,
        out_keys: Sequence[NestedKey] | None = None,
    ) -> None:
        super().__init__()
        self.decoder = decoder
        self.pairs = _check_pairs(pairs)
        default_in = [pixels_key, *(loc_key(p) for p in self.pairs)]
        default_out = [recon_key(p) for p in self.pairs]
        if in_keys is not None:
            _check_key_count("in_keys", in_keys, default_in)
        if out_keys is not None:
            _check_key_count("out_keys", out_keys, default_out)
        self.in_keys = list(in_keys) if in_keys is not None else default_in
        self.out_keys = list(out_keys) if out_keys is not None else default_out

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        pixels = _get(tensordict, self.pixels_key, "TripletDecoder")
        frames, batch_shape = _flat_frames(pixels, self.pixels_key)
        frames = frames_to_float(frames)
        sources = torch.cat([frames[:, PAIR_FRAMES[p][0]] for p in self.pairs])
        locs = [_get(tensordict, key, "TripletDecoder") for key in self.in_keys[1:]]
        locs = torch.cat([loc.reshape(-1, *loc.shape[-2:]) for loc in locs])
        recon = self.decoder(sources, locs).chunk(len(self.pairs))
        for key, value in zip(self.out_keys, recon, strict=True):
            if len(batch_shape) != 1:
                value = value.unflatten(0, batch_shape)
            tensordict.set(key, value)
        return tensordict
