"""Reconstruction loss of the source-conditioned decoder."""

from __future__ import annotations

from dataclasses import dataclass

import torch
from tensordict import TensorDict, TensorDictBase
from tensordict.utils import NestedKey
from torchrl.objectives import LossModule

from dlam.keys import FORWARD_PAIRS, PAIR_FRAMES, PIXELS_KEY, recon_key
from dlam.modules.tokenizer import frames_to_float
from dlam.objectives.common import get_checked

__all__ = ["ReconstructionLoss"]


class ReconstructionLoss(LossModule):
    """``L_rec``: mean squared error over pixels, channels, the forward pairs and the batch.

    Keyword Args:
        coef (float): λ_rec. Defaults to 1.

    Returns a TensorDict with ``loss_rec`` (weighted, differentiable) and ``rec_mse`` (raw,
    detached).
    """

    @dataclass
    class _AcceptedKeys:
        """Configurable keys.

        Attributes:
            pixels (NestedKey): triplet frames ``[B, 3, C, H, W]``. Defaults to ``"pixels"``.
            recon_ab, recon_bc, recon_ac (NestedKey): reconstructions ``[B, C, H, W]``.
                Default to ``("recon", <pair>)``.
        """

        pixels: NestedKey = PIXELS_KEY
        recon_ab: NestedKey = recon_key("ab")
        recon_bc: NestedKey = recon_key("bc")
        recon_ac: NestedKey = recon_key("ac")

    default_keys = _AcceptedKeys
    tensor_keys: _AcceptedKeys
    out_keys = ["loss_rec", "rec_mse"]

    def __init__(self, *, coef: float = 1.0) -> None:
        super().__init__()
        self.coef = coef

    def _forward_value_estimator_keys(self, **kwargs) -> None:
        pass

    @property
    def in_keys(self) -> list[NestedKey]:
        keys = self.tensor_keys
        return [keys.pixels, keys.recon_ab, keys.recon_bc, keys.recon_ac]

    def forward(self, tensordict: TensorDictBase) -> TensorDict:
        frames = frames_to_float(
            get_checked(tensordict, self.tensor_keys.pixels, "ReconstructionLoss")
        )
        errors = []
        for pair in FORWARD_PAIRS:
            recon = get_checked(
                tensordict, getattr(self.tensor_keys, f"recon_{pair}"), "ReconstructionLoss"
            )
            target = frames[:, PAIR_FRAMES[pair][1]]
            if recon.shape != target.shape:
                raise ValueError(
                    f"reconstruction of pair {pair!r} has shape {tuple(recon.shape)}; "
                    f"the target frame has {tuple(target.shape)}"
                )
            errors.append((recon.float() - target).pow(2).mean())
        mse = torch.stack(errors).mean()
        return TensorDict({"loss_rec": self.coef * mse, "rec_mse": mse.detach()})
