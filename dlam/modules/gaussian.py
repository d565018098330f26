"""Gaussian head: the encoder's raw outputs to a diagonal-Gaussian transition (or a point), and
the posterior as a torch distribution / TensorDict probabilistic module."""

from __future__ import annotations

from typing import Literal

import torch
from tensordict.nn import (
    InteractionType,
    ProbabilisticTensorDictModule,
    ProbabilisticTensorDictSequential,
    TensorDictModule,
    TensorDictModuleBase,
)
from tensordict.nn.distributions import Delta
from tensordict.utils import NestedKey
from torch import nn

from dlam.keys import LATENT_KEY

__all__ = [
    "HEAD_MODES",
    "GaussianHead",
    "GaussianPosterior",
    "HeadMode",
    "LatentNormal",
    "LogVarToScale",
    "posterior_distribution",
]

HeadMode = Literal["gaussian", "deterministic", "fixed_sigma"]
HEAD_MODES: tuple[str, ...] = ("gaussian", "deterministic", "fixed_sigma")


class GaussianHead(nn.Module):
    """ℓ = clip(ℓ̃, ℓ_min, ℓ_max), σ = exp(ℓ / 2).

    Modes:
        - ``"gaussian"``: the DLAM posterior.
        - ``"fixed_sigma"``: σ ≡ 1 (ℓ ≡ 0), for ``dlam_mean_only``.
        - ``"deterministic"``: a point embedding (``lam``, ``alam``); ``log_var`` is returned as
          zeros so that downstream code keeps one layout, and no loss of those variants reads it.

    Keyword Args:
        mode (str): one of :data:`HEAD_MODES`. Defaults to ``"gaussian"``.
        log_var_min (float): ℓ_min. Defaults to -10.
        log_var_max (float): ℓ_max. Defaults to 2.

    Shape:
        loc, raw_log_var ``[B, K, d]`` → loc, log_var ``[B, K, d]`` (float32).
    """

    def __init__(
        self, *, mode: HeadMode = "gaussian", log_var_min: float = -10.0, log_var_max: float = 2.0
    ) -> None:
        super().__init__()
        if mode not in HEAD_MODES:
            raise ValueError(f"mode={mode!r}; expected one of {HEAD_MODES}")
        if not log_var_min < log_var_max:
            raise ValueError(f"log_var_min={log_var_min} must be below log_var_max={log_var_max}")
        self.mode = mode
        self.log_var_min = log_var_min
        self.log_var_max = log_var_max

    @property
    def is_distributional(self) -> bool:
        return self.mode != "deterministic"

    def forward(
        self, loc: torch.Tensor, raw_log_var: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor]:
        loc = loc.float()
        if self.mode == "gaussian":
            log_var = raw_log_var.float().clamp(self.log_var_min, self.log_var_max)
        else:
            log_var = torch.zeros_like(loc)
        return loc, log_var

    def distribution(
        self, loc: torch.Tensor, log_var: torch.Tensor
    ) -> torch.distributions.Distribution:
        """The posterior of this head's outputs (:func:`posterior_distribution` in its mode)."""
        return posterior_distribution(loc, log_var, mode=self.mode)

    def extra_repr(self) -> str:
        return f"mode={self.mode}, log_var_min={self.log_var_min}, log_var_max={self.log_var_max}"


class LatentNormal(torch.distributions.Normal):
    """``N(loc, scale²)`` element-wise, whose deterministic sample is its mean.

    A :class:`torch.distributions.Normal` with the ``deterministic_sample`` attribute that
    :class:`~tensordict.nn.ProbabilisticTensorDictModule` reads under
    ``InteractionType.DETERMINISTIC``: the posterior mean μ.
    """

    @property
    def deterministic_sample(self) -> torch.Tensor:
        return self.loc


def posterior_distribution(
    loc: torch.Tensor, log_var: torch.Tensor, *, mode: HeadMode = "gaussian"
) -> torch.distributions.Distribution:
    """The posterior of :class:`GaussianHead` outputs as a torch distribution.

    Args:
        loc: μ ``[..., K, d]``.
        log_var: the clipped ℓ ``[..., K, d]`` (zeros for the fixed-σ and point heads).

    Keyword Args:
        mode: the head mode: ``"gaussian"`` and ``"fixed_sigma"`` give
            :class:`LatentNormal` ``(μ, exp(ℓ / 2))`` (σ ≡ 1 for fixed-σ, as the head writes
            ℓ ≡ 0); ``"deterministic"`` gives a point mass at μ
            (:class:`tensordict.nn.distributions.Delta`, whose samples are μ in every
            interaction type).
    """
    if mode not in HEAD_MODES:
        raise ValueError(f"mode={mode!r}; expected one of {HEAD_MODES}")
    if mode == "deterministic":
        return Delta(loc)
    return LatentNormal(loc, (0.5 * log_var).exp())


class LogVarToScale(nn.Module):
    """σ = exp(ℓ / 2).

    Shape:
        log_var ``[..., K, d]`` → scale ``[..., K, d]``.
    """

    def forward(self, log_var: torch.Tensor) -> torch.Tensor:
        return (0.5 * log_var).exp()


class GaussianPosterior(ProbabilisticTensorDictSequential):
    """The posterior of one pair as a TensorDict distribution module (tensordict's
    parameter-network + distribution-module layout).

    Runs ``network`` (optional: any TensorDict module writing ``loc_key`` and ``log_var_key``,
    e.g. a :class:`~dlam.modules.TripletEncoder`), writes σ = exp(ℓ / 2) under ``scale_key``, then
    a :class:`~tensordict.nn.ProbabilisticTensorDictModule` over :class:`LatentNormal` (μ, σ)
    writes a sample under ``sample_key``. The sample follows
    :func:`~tensordict.nn.set_interaction_type`: ``DETERMINISTIC`` (the default) gives μ,
    ``RANDOM`` a reparameterised draw (``rsample``, differentiable in μ and ℓ).
    :meth:`get_dist` returns the distribution (``log_prob``, ``rsample``, ``entropy``).

    With ``mode="fixed_sigma"`` the head writes ℓ ≡ 0, so the posterior is N(μ, 1) as in
    ``dlam_mean_only``; with ``mode="deterministic"`` (``lam``, ``alam``) it is a point mass at
    μ (:class:`~tensordict.nn.distributions.Delta`): every interaction type returns μ, and
    ``log_prob`` is the Dirac density's, +inf at μ and −inf elsewhere, per token (``[..., K]``).

    Args:
        network (TensorDictModuleBase, optional): the parameter network. ``None`` reads
            ``loc_key`` / ``log_var_key`` already in the input.

    Keyword Args:
        mode (str): one of :data:`HEAD_MODES`. Defaults to ``"gaussian"``.
        pair (str): the pair whose default keys are used. Defaults to ``"ab"``.
        loc_key, log_var_key, scale_key, sample_key, log_prob_key (NestedKey, optional):
            default to ``("latent", pair, "loc" | "log_var" | "scale" | "sample" |
            "log_prob")``.
        return_log_prob (bool): also write the sample's element-wise log-density under
            ``log_prob_key``. Defaults to ``False``.
        default_interaction_type (InteractionType): used outside any
            ``set_interaction_type`` block. Defaults to ``DETERMINISTIC``.

    Keys:
        - in: ``network``'s in-keys, or ``loc_key``, ``log_var_key`` ``[*B, K, d]``.
        - out: ``scale_key``, ``sample_key`` ``[*B, K, d]``; ``log_prob_key`` ``[*B, K, d]``
          (``[*B, K]`` for the point mass) with ``return_log_prob``.

    Examples:
        >>> import torch
        >>> from tensordict import TensorDict
        >>> from tensordict.nn import InteractionType, set_interaction_type
        >>> posterior = GaussianPosterior(return_log_prob=True)
        >>> td = TensorDict({("latent", "ab", "loc"): torch.zeros(2, 1, 3),
        ...                  ("latent", "ab", "log_var"): torch.zeros(2, 1, 3)}, [2])
        >>> with set_interaction_type(InteractionType.RANDOM):
        ...     td = posterior(td)
        >>> td["latent", "ab", "sample"].shape
        torch.Size([2, 1, 3])
    """

    def __init__(
        self,
        network: TensorDictModuleBase | None = None,
        *,
        mode: HeadMode = "gaussian",
        pair: str = "ab",
        loc_key: NestedKey | None = None,
        log_var_key: NestedKey | None = None,
        scale_key: NestedKey | None = None,
        sample_key: NestedKey | None = None,
        log_prob_key: NestedKey | None = None,
        return_log_prob: bool = False,
        default_interaction_type: InteractionType = InteractionType.DETERMINISTIC,
    ) -> None:
        if mode not in HEAD_MODES:
            raise ValueError(f"mode={mode!r}; expected one of {HEAD_MODES}")
        loc = loc_key if loc_key is not None else (LATENT_KEY, pair, "loc")
        log_var = log_var_key if log_var_key is not None else (LATENT_KEY, pair, "log_var")
        scale = scale_key if scale_key is not None else (LATENT_KEY, pair, "scale")
        sample = sample_key if sample_key is not None else (LATENT_KEY, pair, "sample")
        log_prob = log_prob_key if log_prob_key is not None else (LATENT_KEY, pair, "log_prob")
        to_scale = TensorDictModule(LogVarToScale(), in_keys=[log_var], out_keys=[scale])
        if mode == "deterministic":
            dist_in_keys: dict[str, NestedKey] = {"param": loc}
            dist_class: type = Delta
        else:
            dist_in_keys = {"loc": loc, "scale": scale}
            dist_class = LatentNormal
        distribution = ProbabilisticTensorDictModule(
            in_keys=dist_in_keys,
            out_keys=[sample],
            distribution_class=dist_class,
            default_interaction_type=default_interaction_type,
            return_log_prob=return_log_prob,
            log_prob_keys=[log_prob],
        )
        modules = [to_scale, distribution] if network is None else [network, to_scale, distribution]
        super().__init__(*modules)
        self.mode = mode
