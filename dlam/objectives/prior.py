"""KL prior of the forward posteriors towards N(0, I), with a free-nats floor."""

from __future__ import annotations

from dataclasses import dataclass

import torch
from tensordict import TensorDict, TensorDictBase
from tensordict.utils import NestedKey
from torchrl.objectives import LossModule

from dlam.keys import FORWARD_PAIRS
from dlam.objectives.common import (
    TripletPosteriorKeys,
    check_reduction,
    get_checked,
    reduce_per_sample,
)

__all__ = ["PriorLoss", "gaussian_kl"]

_FREE_NATS_MODES = ("total", "per_token", "per_dim")


def gaussian_kl(loc: torch.Tensor, log_var: torch.Tensor) -> torch.Tensor:
    """Element-wise ``KL(N(μ, e^ℓ) ‖ N(0, 1)) = ½(μ² + e^ℓ − 1 − ℓ)`` (same shape as the input)."""
    loc, log_var = loc.float(), log_var.float()
    return 0.5 * (loc.pow(2) + log_var.exp() - 1.0 - log_var)


class PriorLoss(LossModule):
    """``L_prior``: per example and forward pair, ``max(KL(q ‖ N(0, I)), free_nats)`` with the KL
    summed over the K·d dimensions, then averaged over the pairs and the batch.

    Keyword Args:
        free_nats (float): the floor, per example and pair in every mode (the floors of the parts
            add up to it). Defaults to 1.
        free_nats_mode (str): where the floor applies, per example and pair, before the average
            over the pairs and the batch:

            - ``"total"`` (the paper): one floor on the K·d sum,
              ``max(Σ_kj KL_kj, free_nats)``;
            - ``"per_token"`` (a departure): each token slot's KL is floored at ``free_nats / K``
              before summing, ``Σ_k max(Σ_j KL_kj, free_nats / K)``, so one busy slot cannot
              hide K − 1 collapsed ones;
            - ``"per_dim"`` (a departure): each of the K·d dimensions' KL is floored at
              ``free_nats / (K·d)`` before summing, ``Σ_kj max(KL_kj, free_nats / (K·d))``, so a
              dimension's log-variance gets the KL's gradient as soon as that dimension's own KL
              passes its share, whatever the other dimensions do.

            A floored part passes no gradient. Defaults to ``"total"``.
        coef (float): λ_prior. Defaults to 1.
        reduction (str): ``"mean"`` (the default), ``"sum"`` or ``"none"`` over the examples
            (``loss_prior`` ``[B]``: each example's floored KL averaged over the three pairs).

    Returns ``loss_prior`` (weighted) and ``kl`` (raw KL summed over K·d, before the floor,
    averaged over pairs and batch; detached).
    """

    @dataclass
    class _AcceptedKeys(TripletPosteriorKeys):
        """Configurable keys: the posteriors of the forward pairs."""

    default_keys = _AcceptedKeys
    tensor_keys: _AcceptedKeys
    out_keys = ["loss_prior", "kl"]

    def __init__(
        self,
        *,
        free_nats: float = 1.0,
        free_nats_mode: str = "total",
        coef: float = 1.0,
        reduction: str = "mean",
    ) -> None:
        super().__init__()
        self.reduction = check_reduction(reduction, "PriorLoss")
        if free_nats < 0:
            raise ValueError(f"free_nats must be non-negative, got {free_nats}")
        if free_nats_mode not in _FREE_NATS_MODES:
            raise ValueError(
                f"free_nats_mode={free_nats_mode!r}; expected one of {_FREE_NATS_MODES}"
            )
        self.free_nats = free_nats
        self.free_nats_mode = free_nats_mode
        self.coef = coef

    def _forward_value_estimator_keys(self, **kwargs) -> None:
        pass

    @property
    def in_keys(self) -> list[NestedKey]:
        return [
            getattr(self.tensor_keys, f"{kind}_{p}")
            for p in FORWARD_PAIRS
            for kind in ("loc", "log_var")
        ]

    def forward(self, tensordict: TensorDictBase) -> TensorDict:
        floored, raw = [], []
        for pair in FORWARD_PAIRS:
            loc = get_checked(tensordict, getattr(self.tensor_keys, f"loc_{pair}"), "PriorLoss")
            log_var = get_checked(
                tensordict, getattr(self.tensor_keys, f"log_var_{pair}"), "PriorLoss"
            )
            if loc.shape != log_var.shape or loc.ndim != 3:
                raise ValueError(
                    f"pair {pair!r}: loc {tuple(loc.shape)} and log_var {tuple(log_var.shape)} "
                    "must both be [B, K, d]"
                )
            kl_per_dim = gaussian_kl(loc, log_var)  # [B, K, d]
            kl_per_token = kl_per_dim.sum(-1)  # [B, K]
            raw.append(kl_per_token.sum(-1))
            if self.free_nats_mode == "total":
                floored.append(raw[-1].clamp_min(self.free_nats))
            elif self.free_nats_mode == "per_token":
                floor = self.free_nats / kl_per_token.shape[-1]
                floored.append(kl_per_token.clamp_min(floor).sum(-1))
            else:
                floor = self.free_nats / (kl_per_dim.shape[-2] * kl_per_dim.shape[-1])
                floored.append(kl_per_dim.clamp_min(floor).sum((-2, -1)))
        if self.reduction == "mean":
            loss = torch.stack(floored).mean()
        else:
            loss = reduce_per_sample(torch.stack(floored).mean(0), self.reduction)
        kl = torch.stack(raw).mean()
        return TensorDict({"loss_prior": self.coef * loss, "kl": kl.detach()})
