"""Composition loss over an equal-gap triplet, with the learned shared correlation ρ."""

from __future__ import annotations

from dataclasses import dataclass

import torch
from tensordict import TensorDict, TensorDictBase
from tensordict.utils import NestedKey
from torch import nn
from torchrl.objectives import LossModule

from dlam.modules.operators import compose_additive, compose_gaussians
from dlam.objectives.common import (
    TripletPosteriorKeys,
    check_relation_reduction,
    get_checked,
    posterior_discrepancy,
    relation_loss_value,
)

__all__ = ["CompositionLoss"]

_OPERATORS = ("normalized", "additive")


class CompositionLoss(LossModule):
    """``L_comp = D(q_ac, q̄_ac)``: the direct a→c posterior against the composed one.

    With the ``"normalized"`` operator (DLAM), ``q̄_ac`` is :func:`~dlam.modules.compose_gaussians`
    of ``q_ab`` and ``q_bc`` with ``ρ = ρ_max · tanh(r)``; the loss owns the scalar ``r``
    (``rho_raw``, initialised to 0). With ``"additive"`` (the ALAM release) the composed point is
    ``z_ab + z_bc`` and only means are compared.

    Keyword Args:
        lambda_log_var (float): λ_ℓ, the log-variance weight of D. Defaults to 0.1.
        rho_max (float): ρ_max in (0, 1). Defaults to 0.9.
        learn_rho (bool): learn ρ; ``False`` fixes ρ = 0. Defaults to ``True``.
        operator (str): ``"normalized"`` or ``"additive"``. Defaults to ``"normalized"``.
        coef (float): λ_comp. Defaults to 1.
        scale_invariant (bool): the loss is
            :func:`~dlam.objectives.common.scale_invariant_discrepancy` instead of D, so that
            shrinking the latent does not satisfy it (a departure from the paper). Defaults to
            ``False``.
        reduction (str): ``"mean"`` (the default), ``"sum"`` or ``"none"`` (``loss_comp``
            ``[B]``, each example's D) over the examples. The scale-invariant loss is one
            batch-level ratio: ``"sum"`` gives it times the batch size, ``"none"`` is refused.

    Returns ``loss_comp`` (weighted), ``comp_discrepancy`` (raw D, detached, either way) and
    ``rho``.
    """

    @dataclass
    class _AcceptedKeys(TripletPosteriorKeys):
        """Configurable keys: the posteriors of ab, bc and ac."""

    default_keys = _AcceptedKeys
    tensor_keys: _AcceptedKeys
    out_keys = ["loss_comp", "comp_discrepancy", "rho"]

    def __init__(
        self,
        *,
        lambda_log_var: float = 0.1,
        rho_max: float = 0.9,
        learn_rho: bool = True,
        operator: str = "normalized",
        coef: float = 1.0,
        scale_invariant: bool = False,
        reduction: str = "mean",
    ) -> None:
        super().__init__()
        self.reduction = check_relation_reduction(reduction, scale_invariant, "CompositionLoss")
        if not 0 < rho_max < 1:
            raise ValueError(f"rho_max must lie in (0, 1), got {rho_max}")
        if operator not in _OPERATORS:
            raise ValueError(f"operator={operator!r}; expected one of {_OPERATORS}")
        if operator == "additive" and learn_rho:
            raise ValueError("the additive operator has no correlation: use learn_rho=False")
        self.lambda_log_var = lambda_log_var
        self.rho_max = rho_max
        self.learn_rho = learn_rho
        self.operator = operator
        self.coef = coef
        self.scale_invariant = scale_invariant
        if learn_rho:
            self.rho_raw = nn.Parameter(torch.zeros(()))
        else:
            self.register_buffer("rho_raw", torch.zeros(()))

    def _forward_value_estimator_keys(self, **kwargs) -> None:
        pass

    @property
    def rho(self) -> torch.Tensor:
        """The current ρ = ρ_max · tanh(r) (exactly 0 when ρ is not learned)."""
        return self.rho_max * torch.tanh(self.rho_raw)

    @property
    def in_keys(self) -> list[NestedKey]:
        return [
            getattr(self.tensor_keys, f"{kind}_{p}")
            for p in ("ab", "bc", "ac")
            for kind in ("loc", "log_var")
        ]

    def forward(self, tensordict: TensorDictBase) -> TensorDict:
        keys = self.tensor_keys
        loc_ab = get_checked(tensordict, keys.loc_ab, "CompositionLoss")
        loc_bc = get_checked(tensordict, keys.loc_bc, "CompositionLoss")
        loc_ac = get_checked(tensordict, keys.loc_ac, "CompositionLoss")
        if self.operator == "additive":
            composed = compose_additive(loc_ab.float(), loc_bc.float())
            posteriors = (loc_ac, loc_ac, composed, loc_ac)
            log_var_weight = 0.0
            names = ("q_ac", "z_ab + z_bc")
        else:
            log_var_ab = get_checked(tensordict, keys.log_var_ab, "CompositionLoss")
            log_var_bc = get_checked(tensordict, keys.log_var_bc, "CompositionLoss")
            log_var_ac = get_checked(tensordict, keys.log_var_ac, "CompositionLoss")
            posterior_discrepancy(  # shape check of the two adjacent posteriors
                loc_ab, log_var_ab, loc_bc, log_var_bc, log_var_weight=0.0, names=("q_ab", "q_bc")
            )
            loc_bar, log_var_bar = compose_gaussians(
                loc_ab, log_var_ab, loc_bc, log_var_bc, self.rho
            )
            posteriors = (loc_ac, log_var_ac, loc_bar, log_var_bar)
            log_var_weight = self.lambda_log_var
            names = ("q_ac", "composed q_ac")
        per_example = posterior_discrepancy(*posteriors, log_var_weight=log_var_weight, names=names)
        discrepancy = per_example.mean()
        value = relation_loss_value(
            per_example,
            discrepancy,
            posteriors,
            log_var_weight=log_var_weight,
            scale_invariant=self.scale_invariant,
            reduction=self.reduction,
        )
        return TensorDict(
            {
                "loss_comp": self.coef * value,
                "comp_discrepancy": discrepancy.detach(),
                "rho": self.rho.detach(),
            }
        )
