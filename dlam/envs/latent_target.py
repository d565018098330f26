"""Latent targets of policy transfer: a frozen pretrained encoder on H consecutive frame pairs.

For each view ``m`` and step ``h < H`` (paper eq. 9, DESIGN §7)::

    μ_h^m = F_φ(I_{T+h}^m, I_{T+h+1}^m)        (posterior mean only; the log-variance is dropped)

Keys (batch ``[*B]``)::

    in:  ("frame_window", <view>)    uint8/float [*B, ≥ H+1, 3, H_img, W_img]   frames T, T+1, ...
    out: ("latent_target", <view>)   float32     [*B, H, K, d]

Only frames ``T … T+H`` are read: anything later in the window is ignored. The transform works on
replay-buffer or sampler batches (:meth:`LatentTargetTransform.forward`); inside an env the
future frames do not exist, so stepping an env with it raises.
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from tensordict import TensorDictBase
from torch import nn
from torchrl.envs.transforms import Transform

from dlam.keys import frame_window_key, latent_target_key
from dlam.modules.tokenizer import frames_to_float

__all__ = ["LatentTargetTransform", "encode_latent_targets"]


@torch.no_grad()
def encode_latent_targets(
    encoder: nn.Module,
    frames: torch.Tensor,
    horizon: int,
    *,
    batch_size: int | None = None,
) -> torch.Tensor:
    """Posterior means of the ``horizon`` consecutive pairs of a frame window.

    Args:
        encoder: a :class:`~dlam.modules.TransitionEncoder` (``encode_pairs(frames, pairs)``).
        frames: uint8 or float ``[*B, T, 3, H, W]`` with ``T >= horizon + 1``.
        horizon: H.

    Keyword Args:
        batch_size: encode at most this many windows at once (``None``: all).

    Returns:
        float32 ``[*B, H, K, d]``.
    """
    if frames.ndim < 5 or frames.shape[-4] < horizon + 1:
        raise ValueError(
            f"frame window has shape {tuple(frames.shape)}; expected [*B, T >= H + 1 = "
            f"{horizon + 1}, 3, H, W]"
        )
    lead = frames.shape[:-4]
    window = frames[..., : horizon + 1, :, :, :].reshape(-1, horizon + 1, *frames.shape[-3:])
    pairs = [(h, h + 1) for h in range(horizon)]
    chunks = []
    step = batch_size or max(window.shape[0], 1)
    for start in range(0, window.shape[0], step):
        part = frames_to_float(window[start : start + step])
        loc = encoder.encode_pairs(part, pairs).loc  # [H, b, K, d]
        chunks.append(loc.float().transpose(0, 1))
    loc = torch.cat(chunks, dim=0)
    return loc.reshape(*lead, horizon, *loc.shape[-2:])


class LatentTargetTransform(Transform):
    """Writes ``("latent_target", <view>)`` from frame windows with a frozen encoder.

    Args:
        encoder: the pretrained :class:`~dlam.modules.TransitionEncoder` (e.g.
            ``load_pretrained(path).encoder``); it is put in eval mode and frozen.
        views: camera views to label.
        horizon: H, the number of pairs per window.

    Keyword Args:
        in_keys: frame windows, one per view. Default ``("frame_window", view)``.
        out_keys: latent targets, one per view. Default ``("latent_target", view)``.
        batch_size: encode at most this many windows per encoder call.

    Examples:
        >>> transform = LatentTargetTransform(load_pretrained(ckpt).encoder, ["corner2"], 5)
        >>> batch = transform(sampler.sample(32))  # doctest: +SKIP
        >>> batch["latent_target", "corner2"].shape  # doctest: +SKIP
        torch.Size([32, 5, 4, 32])
    """

    def __init__(
        self,
        encoder: nn.Module,
        views: Sequence[str],
        horizon: int,
        *,
        in_keys: Sequence | None = None,
        out_keys: Sequence | None = None,
        batch_size: int | None = None,
    ) -> None:
        views = list(views)
        if not views:
            raise ValueError("LatentTargetTransform needs at least one view")
        if horizon < 1:
            raise ValueError(f"horizon must be >= 1, got {horizon}")
        in_keys = list(in_keys) if in_keys is not None else [frame_window_key(v) for v in views]
        out_keys = list(out_keys) if out_keys is not None else [latent_target_key(v) for v in views]
        if len(in_keys) != len(views) or len(out_keys) != len(views):
            raise ValueError(
                f"got {len(in_keys)} in_keys and {len(out_keys)} out_keys for {len(views)} views"
            )
        super().__init__(in_keys=in_keys, out_keys=out_keys)
        self.encoder = encoder.eval().requires_grad_(False)
        self.views = views
        self.horizon = horizon
        self.batch_size = batch_size

    def train(self, mode: bool = True) -> LatentTargetTransform:
        """The encoder stays frozen in eval mode whatever ``mode`` is."""
        super().train(mode)
        self.encoder.eval()
        return self

    def _apply_transform(self, frames: torch.Tensor) -> torch.Tensor:
        return encode_latent_targets(self.encoder, frames, self.horizon, batch_size=self.batch_size)

    def _call(self, next_tensordict: TensorDictBase) -> TensorDictBase:
        raise RuntimeError(
            "LatentTargetTransform needs future frames T+1 ... T+H, which an env step does not "
            "have; apply it to sampled batches (transform(batch)) or to a replay buffer instead"
        )
