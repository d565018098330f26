"""Reconstruction loss of the source-conditioned decoder."""

from __future__ import annotations

from dataclasses import dataclass

import torch
from tensordict import TensorDict, TensorDictBase
from tensordict.utils import NestedKey
from torchrl.objectives import LossModule

from dlam.keys import FORWARD_PAIRS, PAIR_FRAMES, PIXELS_KEY, recon_key
from dlam.modules.tokenizer import frames_to_float
from dlam.objectives.common import check_reduction, get_checked, reduce_per_sample

__all__ = ["ReconstructionLoss"]


class ReconstructionLoss(LossModule):
    """``L_rec``: mean squared error over pixels, channels, the forward pairs and the batch.

    Keyword Args:
        coef (float): λ_rec. Defaults to 1.
        change_weight (float): a departure from the paper, off by default: pixels whose value
            changes between source and target (``max_c |O_j − O_i| > change_threshold``) weigh
            ``1 + change_weight`` in the mean instead of 1, so that static background cannot
            dominate the loss. ``rec_mse`` stays the plain MSE. Defaults to 0.
        change_threshold (float): the change threshold on [0, 1] pixel values. Defaults to 0.05.
        reduction (str): ``"mean"`` (the default, over everything), ``"sum"`` (of the
            per-example values) or ``"none"`` (``loss_rec`` ``[B]``: each example's MSE over its
            pixels, channels and the three pairs). With ``change_weight``, ``"mean"`` normalises
            the weights over the batch and the other two per example.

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

    def __init__(
        self,
        *,
        coef: float = 1.0,
        change_weight: float = 0.0,
        change_threshold: float = 0.05,
        reduction: str = "mean",
    ) -> None:
        super().__init__()
        self.reduction = check_reduction(reduction, "ReconstructionLoss")
        if change_weight < 0:
            raise ValueError(f"change_weight must be non-negative, got {change_weight}")
        self.coef = coef
        self.change_weight = change_weight
        self.change_threshold = change_threshold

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
        errors, weighted, per_sample = [], [], []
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
            squared = (recon.float() - target).pow(2)
            errors.append(squared.mean())
            weight = None
            if self.change_weight:
                source = frames[:, PAIR_FRAMES[pair][0]]
                changed = (target - source).abs().amax(dim=1, keepdim=True) > self.change_threshold
                weight = (1.0 + self.change_weight * changed.float()).expand_as(squared)
                weighted.append((squared * weight).sum() / weight.sum())
            if self.reduction != "mean":
                if weight is None:
                    per_sample.append(squared.flatten(1).mean(-1))
                else:
                    weighted_sum = (squared * weight).flatten(1).sum(-1)
                    per_sample.append(weighted_sum / weight.flatten(1).sum(-1))
        mse = torch.stack(errors).mean()
        if self.reduction != "mean":
            objective = reduce_per_sample(torch.stack(per_sample).mean(0), self.reduction)
        else:
            objective = torch.stack(weighted).mean() if weighted else mse
        return TensorDict({"loss_rec": self.coef * objective, "rec_mse": mse.detach()})
