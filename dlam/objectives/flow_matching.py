"""Joint flow matching of the action chunk and the per-view latent-mean chunks (paper §3.4).

The flow path (τ ~ Beta(1.5, 1) scaled into [0.001, 1], ``x_τ = τ · noise + (1 − τ) · x``,
target velocity ``u = noise − x``) and its Euler integration live in
:mod:`dlam.modules.flow.ode`; :func:`euler_integrate`, :func:`flow_interpolate`,
:func:`flow_target_velocity` and :func:`sample_flow_time` are re-exported here.

The loss is ``λ_u L_FM^u + Σ_m λ_m L_FM^m``: one per-element L1 (the public ALAM release) or MSE
term per stream, averaged over the valid (non-padded) chunk steps and the stream's features.
The targets are taken in the actor's units (:meth:`FlowVelocityModel.normalize_targets`: per-
dimension normalised with ``normalization="mean_std"``, raw with ``"none"``), so every stream's
loss weight means the same whatever the scale of its data.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Literal, Protocol

import torch
from tensordict import TensorDict, TensorDictBase
from tensordict.utils import NestedKey
from torchrl.objectives import LossModule

from dlam.keys import ACTION_CHUNK_KEY, ACTION_IS_PAD_KEY, LATENT_TARGET_KEY
from dlam.modules.flow.ode import (
    euler_integrate,
    flow_interpolate,
    flow_target_velocity,
    sample_flow_time,
)
from dlam.objectives.common import get_checked

__all__ = [
    "FLOW_ERRORS",
    "FlowMatchingLoss",
    "FlowVelocityModel",
    "euler_integrate",
    "flow_interpolate",
    "flow_target_velocity",
    "masked_flow_error",
    "sample_flow_time",
]

FlowError = Literal["l1", "mse"]
#: Per-element error choices of :class:`FlowMatchingLoss`.
FLOW_ERRORS: tuple[str, ...] = ("l1", "mse")


def masked_flow_error(
    prediction: torch.Tensor,
    target: torch.Tensor,
    is_pad: torch.Tensor | None,
    kind: FlowError = "l1",
) -> torch.Tensor:
    """Mean per-element error over the valid chunk steps and all features.

    Args:
        prediction, target: ``[B, H, ...]``.
        is_pad: bool ``[B, H]``, True where the step is padding (excluded); ``None``: all valid.
        kind: ``"l1"`` or ``"mse"``.

    Returns:
        A float32 scalar (0 when every step is padded).
    """
    if prediction.shape != target.shape:
        raise ValueError(
            f"prediction {tuple(prediction.shape)} and target {tuple(target.shape)} differ"
        )
    diff = prediction.float() - target.float()
    if kind == "l1":
        error = diff.abs()
    elif kind == "mse":
        error = diff.pow(2)
    else:
        raise ValueError(f"kind={kind!r}; expected one of {FLOW_ERRORS}")
    per_step = error.flatten(2).mean(-1)  # [B, H]
    if is_pad is None:
        return per_step.mean()
    if is_pad.shape != per_step.shape:
        raise ValueError(
            f"action_is_pad has shape {tuple(is_pad.shape)}; expected [B, H] = "
            f"{tuple(per_step.shape)}"
        )
    valid = (~is_pad.bool()).to(per_step.dtype)
    return (per_step * valid).sum() / valid.sum().clamp_min(1.0)


class FlowVelocityModel(Protocol):
    """What :class:`FlowMatchingLoss` needs from the actor (see
    :class:`dlam.modules.FlowMatchingActor`).

    Attributes:
        latent_views: the views whose latent-mean chunks the model generates (empty: action-only).
    """

    latent_views: tuple[str, ...]

    def normalize_targets(
        self, action: torch.Tensor, latents: Mapping[str, torch.Tensor]
    ) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
        """The targets ``[B, H, A]`` and ``{view: [B, H, K, d]}`` in the velocity's units."""

    def condition(self, tensordict: TensorDictBase) -> torch.Tensor:
        """Conditioning tokens ``[B, Nc, width]`` from images, instruction and state."""

    def velocity(
        self,
        condition: torch.Tensor,
        action: torch.Tensor,
        latents: Mapping[str, torch.Tensor],
        tau: torch.Tensor,
    ) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
        """Predicted velocities of the noisy action ``[B, H, A]`` and latents ``[B, H, K, d]``."""


class FlowMatchingLoss(LossModule):
    """``λ_u L_FM^u + Σ_m λ_m L_FM^m``: joint flow matching of actions and per-view latent means.

    Args:
        actor: a :class:`FlowVelocityModel` (the :class:`~dlam.modules.FlowMatchingActor`); its
            ``latent_views`` decide which latent streams are trained (none: action-only). The
            images, instruction and state are read through the actor (``actor.condition``), so
            from the actor's keys (:meth:`FlowMatchingActor.set_keys
            <dlam.modules.FlowMatchingActor.set_keys>`); they lead :attr:`in_keys`. The target
            chunk is read from the actor's ``tensor_keys.action_chunk`` when it has one (the
            key it writes its chunks to) unless :meth:`set_keys` names another.

    Keyword Args:
        action_coef (float): λ_u. Defaults to 1.
        latent_coef (float or mapping of view to float): λ_m, one value for every view or one per
            view. Defaults to 1.
        error (str): ``"l1"`` (the public ALAM release) or ``"mse"``. Defaults to ``"l1"``.
        time_alpha, time_beta (float): the Beta distribution of τ. Defaults to 1.5 and 1.
        time_min (float): smallest τ. Defaults to 0.001.

    Returns a TensorDict with ``loss_action`` and ``loss_latent_<view>`` (weighted,
    differentiable; their sum is the objective) and the raw ``fm_action`` / ``fm_latent_<view>``
    (detached). Padded steps (``action_is_pad`` True) are excluded from every term.
    """

    @dataclass
    class _AcceptedKeys:
        """Configurable keys.

        Attributes:
            action_chunk (NestedKey): target action chunk ``[B, H, A]``. Defaults to
                ``("vla_action", "chunk")``.
            action_is_pad (NestedKey): bool ``[B, H]``, True on padded steps. Defaults to
                ``"action_is_pad"``; a missing entry means no padding.
            latent_target (NestedKey): root of the latent-mean targets; view ``m`` is read from
                ``(*latent_target, m)`` ``[B, H, K, d]``. Defaults to ``"latent_target"``.
        """

        action_chunk: NestedKey = ACTION_CHUNK_KEY
        action_is_pad: NestedKey = ACTION_IS_PAD_KEY
        latent_target: NestedKey = LATENT_TARGET_KEY

    default_keys = _AcceptedKeys
    tensor_keys: _AcceptedKeys

    def __init__(
        self,
        actor: FlowVelocityModel,
        *,
        action_coef: float = 1.0,
        latent_coef: float | Mapping[str, float] = 1.0,
        error: FlowError = "l1",
        time_alpha: float = 1.5,
        time_beta: float = 1.0,
        time_min: float = 0.001,
    ) -> None:
        super().__init__()
        if error not in FLOW_ERRORS:
            raise ValueError(f"error={error!r}; expected one of {FLOW_ERRORS}")
        if not 0.0 <= time_min < 1.0:
            raise ValueError(f"time_min must be in [0, 1), got {time_min}")
        self.actor = actor
        self.latent_views = tuple(actor.latent_views)
        actor_chunk = getattr(getattr(actor, "tensor_keys", None), "action_chunk", None)
        if actor_chunk is not None:
            self.set_keys(action_chunk=actor_chunk)
        if isinstance(latent_coef, Mapping):
            missing = sorted(set(self.latent_views) - set(latent_coef))
            extra = sorted(set(latent_coef) - set(self.latent_views))
            if missing or extra:
                raise ValueError(
                    f"latent_coef names views {sorted(latent_coef)}; the actor generates "
                    f"{list(self.latent_views)} (missing {missing}, unknown {extra})"
                )
            self.latent_coef = {v: float(latent_coef[v]) for v in self.latent_views}
        else:
            self.latent_coef = {v: float(latent_coef) for v in self.latent_views}
        self.action_coef = float(action_coef)
        self.error = error
        self.time_alpha, self.time_beta, self.time_min = time_alpha, time_beta, time_min

    def _forward_value_estimator_keys(self, **kwargs) -> None:
        pass

    def latent_key(self, view: str) -> NestedKey:
        """``(*latent_target, view)``: the target of view ``view``."""
        root = self.tensor_keys.latent_target
        return (*root, view) if isinstance(root, tuple) else (root, view)

    @property
    def in_keys(self) -> list[NestedKey]:
        """The actor's in_keys (the conditioning), then the target chunk, its padding mask and
        every latent view's target."""
        keys = self.tensor_keys
        return [
            *getattr(self.actor, "in_keys", ()),
            keys.action_chunk,
            keys.action_is_pad,
            *map(self.latent_key, self.latent_views),
        ]

    @property
    def out_keys(self) -> list[str]:
        names = ["loss_action", *(f"loss_latent_{v}" for v in self.latent_views)]
        return names + ["fm_action", *(f"fm_latent_{v}" for v in self.latent_views)]

    def draw(
        self, targets: Mapping[str, torch.Tensor], generator: torch.Generator | None = None
    ) -> tuple[dict[str, torch.Tensor], torch.Tensor]:
        """Noise like each target (float32) and one flow time ``τ [B]`` per example."""
        first = next(iter(targets.values()))
        noise = {
            name: torch.randn(t.shape, device=t.device, generator=generator)
            for name, t in targets.items()
        }
        tau = sample_flow_time(
            first.shape[0],
            alpha=self.time_alpha,
            beta=self.time_beta,
            t_min=self.time_min,
            device=first.device,
            generator=generator,
        )
        return noise, tau

    def forward(self, tensordict: TensorDictBase) -> TensorDict:
        keys = self.tensor_keys
        action = get_checked(tensordict, keys.action_chunk, "FlowMatchingLoss").float()
        if action.ndim != 3:
            raise ValueError(
                f"{keys.action_chunk!r} has shape {tuple(action.shape)}; expected [B, H, A]"
            )
        is_pad = tensordict.get(keys.action_is_pad, default=None)
        targets = {"action": action}
        for view in self.latent_views:
            latent = get_checked(tensordict, self.latent_key(view), "FlowMatchingLoss").float()
            if latent.ndim != 4 or latent.shape[:2] != action.shape[:2]:
                raise ValueError(
                    f"{self.latent_key(view)!r} has shape {tuple(latent.shape)}; expected "
                    f"[B, H, K, d] with [B, H] = {tuple(action.shape[:2])} like the action chunk"
                )
            targets[view] = latent
        action, latents = self.actor.normalize_targets(
            action, {v: targets[v] for v in self.latent_views}
        )
        targets = {"action": action, **latents}
        noise, tau = self.draw(targets)
        noisy = {name: flow_interpolate(x, noise[name], tau) for name, x in targets.items()}
        condition = self.actor.condition(tensordict)
        v_action, v_latents = self.actor.velocity(
            condition, noisy["action"], {v: noisy[v] for v in self.latent_views}, tau
        )
        out: dict[str, torch.Tensor] = {}
        raw = {
            "action": masked_flow_error(
                v_action, flow_target_velocity(action, noise["action"]), is_pad, self.error
            )
        }
        for view in self.latent_views:
            raw[view] = masked_flow_error(
                v_latents[view],
                flow_target_velocity(targets[view], noise[view]),
                is_pad,
                self.error,
            )
        out["loss_action"] = self.action_coef * raw["action"]
        for view in self.latent_views:
            out[f"loss_latent_{view}"] = self.latent_coef[view] * raw[view]
        out["fm_action"] = raw["action"].detach()
        for view in self.latent_views:
            out[f"fm_latent_{view}"] = raw[view].detach()
        return TensorDict(out)
