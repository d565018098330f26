"""Per-dimension normalisation of the policy's actions, state and latent targets.

Statistics (:class:`FeatureStats`: mean, std, min, max over the rows of a feature) are computed
once from the data — the actions and the state from the training split when a policy run starts,
each view's latent targets when the labels are written — and held by a :class:`Normalizer`
inside the actor as buffers, so a policy checkpoint's weights file carries them.

``mean_std`` maps ``x ↦ (x − mean) / scale`` with ``scale = max(std, floor)``, the floor being
``max(absolute_floor, relative_floor · RMS over the feature's dimensions of std)``: a constant
dimension (a fixed gripper, an unused state slot) is not blown up, while a latent whose every
element is small (RMS ≈ 0.003 for DLAM) keeps its own scale. ``none`` is the identity.

Feature names: :data:`ACTION_FEATURE`, :data:`STATE_FEATURE` and :func:`latent_feature` of a view.
Stat files (:func:`save_stats`) are safetensors with the tensors ``<feature>.mean|std|min|max``
and the row counts in the metadata.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import torch
from torch import nn

__all__ = [
    "ACTION_FEATURE",
    "NORMALIZATION_MODES",
    "STATE_FEATURE",
    "FeatureStats",
    "Normalizer",
    "compute_feature_stats",
    "latent_feature",
    "load_stats",
    "save_stats",
]

#: Valid ``normalization`` values of the actor: per-dimension ``mean_std``, or ``none``.
NORMALIZATION_MODES: tuple[str, ...] = ("mean_std", "none")
#: Feature name of the action chunk ``[.., A]``.
ACTION_FEATURE = "action"
#: Feature name of the proprioceptive state ``[.., S]``.
STATE_FEATURE = "state"
#: Default floors of the scale (see the module docstring).
ABSOLUTE_STD_FLOOR = 1e-8
RELATIVE_STD_FLOOR = 1e-2
_FIELDS = ("mean", "std", "min", "max")


def latent_feature(view: str) -> str:
    """``latent/<view>``: the feature name of a view's latent target ``[.., K, d]``."""
    return f"latent/{view}"


@dataclass
class FeatureStats:
    """Per-dimension statistics of one feature over ``count`` rows.

    Attributes:
        mean, std, min, max: float32 tensors of the feature's shape (``[A]``, ``[S]``, ``[K, d]``);
            ``std`` is the population std (``ddof = 0``), unfloored.
        count: number of rows.
    """

    mean: torch.Tensor
    std: torch.Tensor
    min: torch.Tensor
    max: torch.Tensor
    count: int

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(self.mean.shape)

    def scale(
        self,
        *,
        absolute_floor: float = ABSOLUTE_STD_FLOOR,
        relative_floor: float = RELATIVE_STD_FLOOR,
    ) -> torch.Tensor:
        """``max(std, max(absolute_floor, relative_floor · RMS(std)))``, the feature's shape."""
        floor = max(absolute_floor, relative_floor * float(self.std.pow(2).mean().sqrt()))
        return self.std.clamp_min(floor)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready lists (for ``labels.json`` and printouts)."""
        out: dict[str, Any] = {name: getattr(self, name).tolist() for name in _FIELDS}
        out["count"] = self.count
        return out


def compute_feature_stats(rows: torch.Tensor) -> FeatureStats:
    """Statistics of ``rows`` ``[N, *shape]`` over the leading dimension (float64 sums).

    Raises:
        ValueError: no rows.
    """
    if rows.ndim < 1 or rows.shape[0] == 0:
        raise ValueError(f"statistics need at least one row; got shape {tuple(rows.shape)}")
    x = rows.double()
    return FeatureStats(
        mean=x.mean(0).float(),
        std=x.std(0, correction=0).float(),
        min=x.amin(0).float(),
        max=x.amax(0).float(),
        count=int(rows.shape[0]),
    )


def save_stats(path: str | os.PathLike, stats: Mapping[str, FeatureStats]) -> Path:
    """Write ``{feature: stats}`` as one safetensors file; returns its path."""
    from safetensors.torch import save_file

    path = Path(path)
    tensors = {
        f"{name}.{field}": getattr(s, field).contiguous()
        for name, s in stats.items()
        for field in _FIELDS
    }
    counts = json.dumps({name: s.count for name, s in stats.items()})
    tmp = path.with_name(path.name + ".tmp")
    save_file(tensors, str(tmp), metadata={"counts": counts})
    tmp.replace(path)
    return path


def load_stats(path: str | os.PathLike) -> dict[str, FeatureStats]:
    """Inverse of :func:`save_stats`."""
    from safetensors import safe_open

    with safe_open(str(path), framework="pt") as f:
        counts = json.loads(f.metadata()["counts"])
        return {
            name: FeatureStats(
                **{field: f.get_tensor(f"{name}.{field}") for field in _FIELDS}, count=int(count)
            )
            for name, count in counts.items()
        }


def _module_key(name: str) -> str:
    return name.replace("/", "__")


class _Affine(nn.Module):
    """Buffers ``mean`` and ``scale`` of one feature (identity until set)."""

    def __init__(self, shape: tuple[int, ...]) -> None:
        super().__init__()
        self.register_buffer("mean", torch.zeros(shape))
        self.register_buffer("scale", torch.ones(shape))


def _refresh_fitted(module: Normalizer, incompatible_keys: Any) -> None:
    """Load-state-dict post hook: copy the loaded ``fitted`` buffer to the host-side flag."""
    if module.enabled:
        module._fitted = bool(module.fitted)


class Normalizer(nn.Module):
    """Normalises and unnormalises named features with per-dimension statistics.

    Args:
        shapes: ``{feature: shape}`` (e.g. ``{"action": (A,), "latent/corner2": (K, d)}``).

    Keyword Args:
        mode (str): one of :data:`NORMALIZATION_MODES`. Defaults to ``"mean_std"``.

    In ``mean_std`` mode the buffers ``<feature>.mean`` / ``<feature>.scale`` (the feature's shape)
    and ``fitted`` are in the state dict; ``none`` has no buffers. Inputs are ``[..., *shape]``.

    Raises:
        ValueError: an unknown mode (the message lists the choices).

    Examples:
        >>> norm = Normalizer({"action": (2,)})
        >>> x = torch.tensor([[1.0, 10.0], [3.0, 30.0]])
        >>> norm.set_stats({"action": compute_feature_stats(x)})
        >>> norm.normalize("action", x)
        tensor([[-1., -1.],
                [ 1.,  1.]])
    """

    def __init__(self, shapes: Mapping[str, tuple[int, ...]], *, mode: str = "mean_std") -> None:
        super().__init__()
        if mode not in NORMALIZATION_MODES:
            raise ValueError(f"normalization={mode!r}; expected one of {NORMALIZATION_MODES}")
        self.mode = mode
        self.shapes = {name: tuple(shape) for name, shape in shapes.items()}
        self.features = nn.ModuleDict()
        if mode == "mean_std":
            for name, shape in self.shapes.items():
                self.features[_module_key(name)] = _Affine(shape)
            self.register_buffer("fitted", torch.tensor(False))
        # a host-side copy of ``fitted``: no device sync per call (refreshed on load)
        self._fitted = False
        self.register_load_state_dict_post_hook(_refresh_fitted)

    @property
    def enabled(self) -> bool:
        """Whether the mode changes anything (``mean_std``)."""
        return self.mode != "none"

    def _affine(self, name: str) -> _Affine:
        if name not in self.shapes:
            raise KeyError(f"unknown feature {name!r}; the normalizer holds {list(self.shapes)}")
        if not self._fitted:
            raise RuntimeError(
                "the normalizer has no statistics yet: call set_stats (a policy run does it "
                "before training; a checkpoint carries them)"
            )
        return self.features[_module_key(name)]

    @torch.no_grad()
    def set_stats(
        self,
        stats: Mapping[str, FeatureStats],
        *,
        absolute_floor: float = ABSOLUTE_STD_FLOOR,
        relative_floor: float = RELATIVE_STD_FLOOR,
    ) -> None:
        """Copy ``mean`` and the floored :meth:`FeatureStats.scale` of every feature.

        Raises:
            KeyError: a feature has no statistics (the message lists the missing ones).
            ValueError: a feature's statistics have another shape.
        """
        if not self.enabled:
            return
        missing = sorted(set(self.shapes) - set(stats))
        if missing:
            raise KeyError(f"no statistics for the features {missing}; got {sorted(stats)}")
        for name, shape in self.shapes.items():
            if stats[name].shape != shape:
                raise ValueError(
                    f"statistics of {name!r} have shape {list(stats[name].shape)}; expected "
                    f"{list(shape)}"
                )
            affine = self.features[_module_key(name)]
            affine.mean.copy_(stats[name].mean)
            affine.scale.copy_(
                stats[name].scale(absolute_floor=absolute_floor, relative_floor=relative_floor)
            )
        self.fitted.fill_(True)
        self._fitted = True

    def normalize(self, name: str, x: torch.Tensor) -> torch.Tensor:
        """``(x − mean) / scale`` of feature ``name`` (``x`` itself in ``none`` mode)."""
        if not self.enabled:
            return x
        affine = self._affine(name)
        return (x - affine.mean) / affine.scale

    def unnormalize(self, name: str, x: torch.Tensor) -> torch.Tensor:
        """``x · scale + mean``: inverse of :meth:`normalize`."""
        if not self.enabled:
            return x
        affine = self._affine(name)
        return x * affine.scale + affine.mean

    def describe(self) -> dict[str, Any]:
        """``{"mode", "features": {name: shape}}`` (JSON-ready)."""
        return {"mode": self.mode, "features": {n: list(s) for n, s in self.shapes.items()}}
