"""Reversal loss: the forward posterior against the reversed backward posterior."""

from __future__ import annotations

from dataclasses import dataclass

from tensordict import TensorDict, TensorDictBase
from tensordict.utils import NestedKey
from torchrl.objectives import LossModule

from dlam.keys import loc_key, log_var_key
from dlam.modules.operators import reverse_gaussian
from dlam.objectives.common import (
    check_relation_reduction,
    get_checked,
    posterior_discrepancy,
    relation_loss_value,
)

__all__ = ["ReversalLoss"]


class ReversalLoss(LossModule):
    """``L_rev = D(q_ab, R[q_ba])`` with ``R[N(μ, σ²)] = N(−μ, σ²)``.

    For point embeddings (``alam``) pass point latents with zero log-variances: D reduces to
    ``MSE(z_ab + z_ba, 0)``.

    Keyword Args:
        lambda_log_var (float): λ_ℓ. Defaults to 0.1.
        coef (float): λ_rev. Defaults to 1.
        scale_invariant (bool): the loss is
            :func:`~dlam.objectives.common.scale_invariant_discrepancy` instead of D, so that
            shrinking the latent does not satisfy it (a departure from the paper). Defaults to
            ``False``.
        reduction (str): ``"mean"`` (the default), ``"sum"`` or ``"none"`` over the examples,
            as in :class:`~dlam.objectives.CompositionLoss`.

    Returns ``loss_rev`` (weighted) and ``rev_discrepancy`` (raw D, detached, either way).
    """

    @dataclass
    class _AcceptedKeys:
        """Configurable keys (posteriors ``[B, K, d]``).

        Attributes:
            loc_ab, log_var_ab, loc_ba, log_var_ba (NestedKey): default to
                ``("latent", <pair>, "loc" | "log_var")``.
        """

        loc_ab: NestedKey = loc_key("ab")
        log_var_ab: NestedKey = log_var_key("ab")
        loc_ba: NestedKey = loc_key("ba")
        log_var_ba: NestedKey = log_var_key("ba")

    default_keys = _AcceptedKeys
    tensor_keys: _AcceptedKeys
    out_keys = ["loss_rev", "rev_discrepancy"]

    def __init__(
        self,
        *,
        lambda_log_var: float = 0.1,
        coef: float = 1.0,
        scale_invariant: bool = False,
        reduction: str = "mean",
    ) -> None:
        super().__init__()
        self.reduction = check_relation_reduction(reduction, scale_invariant, "ReversalLoss")
        self.lambda_log_var = lambda_log_var
        self.coef = coef
        self.scale_invariant = scale_invariant

    def _forward_value_estimator_keys(self, **kwargs) -> None:
        pass

    @property
    def in_keys(self) -> list[NestedKey]:
        keys = self.tensor_keys
        return [keys.loc_ab, keys.log_var_ab, keys.loc_ba, keys.log_var_ba]

    def forward(self, tensordict: TensorDictBase) -> TensorDict:
        keys = self.tensor_keys
        loc_ab = get_checked(tensordict, keys.loc_ab, "ReversalLoss")
        log_var_ab = get_checked(tensordict, keys.log_var_ab, "ReversalLoss")
        loc_rev, log_var_rev = reverse_gaussian(
            get_checked(tensordict, keys.loc_ba, "ReversalLoss"),
            get_checked(tensordict, keys.log_var_ba, "ReversalLoss"),
        )
        posteriors = (loc_ab, log_var_ab, loc_rev, log_var_rev)
        per_example = posterior_discrepancy(
            *posteriors, log_var_weight=self.lambda_log_var, names=("q_ab", "R[q_ba]")
        )
        discrepancy = per_example.mean()
        value = relation_loss_value(
            per_example,
            discrepancy,
            posteriors,
            log_var_weight=self.lambda_log_var,
            scale_invariant=self.scale_invariant,
            reduction=self.reduction,
        )
        return TensorDict({"loss_rev": self.coef * value, "rev_discrepancy": discrepancy.detach()})
