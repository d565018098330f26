"""Linear probe from latent means to the true action (or the known synthetic displacement).

A closed-form ridge regression from the flattened K·d mean of each k-gap transition to the summed
robot action over that segment, fit on some held-out episodes and scored on the others.
"""

from __future__ import annotations

from typing import Any

import torch
from tensordict import TensorDictBase

from dlam.eval.latents import WindowLatents
from dlam.keys import EPISODE_KEY

__all__ = [
    "PROBE_TARGET_KEYS",
    "RIDGE_GRID",
    "action_probe",
    "episode_split",
    "fit_ridge",
    "linear_probe",
    "r2_score",
    "ridge_path",
    "select_ridge",
]

#: Window keys a probe can target, in order of preference: the summed robot action of each
#: segment ``[W, n, A]``, then the synthetic agent's displacement ``[W, n, 2]``.
PROBE_TARGET_KEYS: tuple[str, ...] = ("action_sum", "displacement")


def ridge_path(
    x: torch.Tensor,
    y: torch.Tensor,
    ridges: list[float] | tuple[float, ...],
    *,
    standardize: bool | torch.Tensor = True,
) -> list[tuple[torch.Tensor, torch.Tensor]]:
    """Closed-form ridge regressions on standardized features, one per λ, from one eigensolve.

    Features are centred and those ``standardize`` selects are scaled by their std; targets are
    centred; the intercept is not penalized. The smaller Gram matrix (``X Xᵀ`` when N ≤ F, else
    ``Xᵀ X``) is diagonalized once, ``G = Q Λ Qᵀ``, and every λ reuses it:
    ``W(λ) = Xᵀ Q (Λ + λ)⁻¹ Qᵀ Y`` (or ``Q (Λ + λ)⁻¹ Qᵀ Xᵀ Y``), the solution of
    ``(XᵀX + λ I) W = Xᵀ Y`` in float64 (the minimum-norm least-squares one at λ = 0).

    Args:
        x: features ``[N, F]``.
        y: targets ``[N, A]``.
        ridges: λ ≥ 0 values on the standardized features.

    Keyword Args:
        standardize: scale every feature (``True``), none (``False``) or those of a bool mask
            ``[F]``. Leave features of one common unit unscaled (pixels): scaled by its std, a
            feature that barely varies on the fit rows (a pixel that changes in a few pairs) is
            magnified without bound and its weight, fit to noise, explodes on rows where it
            does vary. Defaults to ``True``.

    Returns:
        ``(weight [F, A], bias [A])`` per λ, in the original feature units:
        ``y ≈ x @ weight + bias``.
    """
    if x.ndim != 2 or y.ndim != 2 or x.shape[0] != y.shape[0]:
        raise ValueError(f"x {tuple(x.shape)} and y {tuple(y.shape)} must be [N, F] and [N, A]")
    if any(r < 0 for r in ridges):
        raise ValueError(f"ridge values must be non-negative, got {list(ridges)}")
    x, y = x.double(), y.double()
    x_mean, y_mean = x.mean(0), y.mean(0)
    scale = torch.where(
        torch.as_tensor(standardize, dtype=torch.bool).expand(x.shape[1]),
        x.std(0, unbiased=False).clamp_min(1e-8),
        1.0,
    )
    xs, yc = (x - x_mean) / scale, y - y_mean
    dual = xs.shape[0] <= xs.shape[1]
    evals, q = torch.linalg.eigh(xs @ xs.T if dual else xs.T @ xs)
    projected = q.T @ (yc if dual else xs.T @ yc)  # [r, A]
    keep = evals > evals.max().clamp_min(1e-300) * 1e-12
    out = []
    for ridge in ridges:
        inverse = torch.where(keep, 1.0 / (evals + ridge).clamp_min(1e-300), 0.0)
        w = q @ (inverse[:, None] * projected)
        weight = (xs.T @ w if dual else w) / scale[:, None]
        out.append((weight, y_mean - x_mean @ weight))
    return out


def fit_ridge(
    x: torch.Tensor, y: torch.Tensor, *, ridge: float = 1.0, standardize: bool | torch.Tensor = True
) -> tuple[torch.Tensor, torch.Tensor]:
    """One ridge regression (see :func:`ridge_path`).

    Args:
        x: features ``[N, F]``.
        y: targets ``[N, A]``.

    Keyword Args:
        ridge: λ ≥ 0 on standardized features. Defaults to 1.
        standardize: which features are scaled by their std (see :func:`ridge_path`).

    Returns:
        ``(weight [F, A], bias [A])``: ``y ≈ x @ weight + bias``.
    """
    return ridge_path(x, y, [ridge], standardize=standardize)[0]


def r2_score(pred: torch.Tensor, y: torch.Tensor) -> torch.Tensor:
    """Coefficient of determination per target dimension, ``1 − SSE / SST``.

    Args:
        pred, y: ``[N, A]``.

    Returns:
        ``[A]``; NaN for a constant target dimension.
    """
    pred, y = pred.double(), y.double()
    sse = (y - pred).pow(2).sum(0)
    sst = (y - y.mean(0)).pow(2).sum(0)
    return torch.where(sst > 0, 1 - sse / sst.clamp_min(1e-300), torch.full_like(sst, torch.nan))


def episode_split(
    groups: torch.Tensor, *, train_fraction: float = 0.5, seed: int = 0
) -> torch.Tensor:
    """Assign whole episodes to the fit or the score side.

    Args:
        groups: episode id per sample ``[N]``.

    Keyword Args:
        train_fraction: share of the episodes used to fit. Defaults to 0.5.
        seed: shuffling seed. Defaults to 0.

    Returns:
        bool ``[N]``, ``True`` for fit samples; both sides hold at least one episode.

    Raises:
        ValueError: fewer than two episodes.
    """
    episodes = groups.unique()
    if episodes.numel() < 2:
        raise ValueError(f"an episode split needs at least 2 episodes, got {episodes.numel()}")
    order = episodes[
        torch.randperm(episodes.numel(), generator=torch.Generator().manual_seed(seed))
    ]
    n_train = min(max(1, round(train_fraction * episodes.numel())), episodes.numel() - 1)
    return torch.isin(groups, order[:n_train])


#: λ candidates of the episode-grouped cross-validation (``ridge=None``).
RIDGE_GRID: tuple[float, ...] = (1e-3, 1e-2, 1e-1, 1.0, 10.0, 100.0, 1000.0)


def select_ridge(
    features: torch.Tensor,
    targets: torch.Tensor,
    groups: torch.Tensor,
    *,
    grid: tuple[float, ...] = RIDGE_GRID,
    folds: int = 4,
    standardize: bool | torch.Tensor = True,
) -> float:
    """λ with the best mean R² under episode-grouped K-fold cross-validation.

    Args:
        features: ``[N, F]``; targets: ``[N, A]``; groups: episode id per sample ``[N]``.

    Keyword Args:
        grid: candidate λ values.
        folds: number of folds (capped by the number of episodes).
        standardize: which features are scaled by their std (see :func:`ridge_path`).

    Returns:
        The chosen λ (the largest candidate when fewer than 2 episodes leave no fold).
    """
    episodes = groups.unique()
    folds = min(folds, episodes.numel())
    if folds < 2:
        return max(grid)
    fold_of = {int(e): i % folds for i, e in enumerate(episodes.tolist())}
    fold = torch.tensor([fold_of[int(g)] for g in groups.tolist()])
    scores = torch.zeros(len(grid), dtype=torch.float64)
    for f in range(folds):
        held = fold == f
        for i, (weight, bias) in enumerate(
            ridge_path(features[~held], targets[~held], grid, standardize=standardize)
        ):
            r2 = r2_score(features[held].double() @ weight + bias, targets[held])
            scores[i] += r2.nanmean() if (~r2.isnan()).any() else -torch.inf
    return grid[int(scores.argmax())]


def linear_probe(
    features: torch.Tensor,
    targets: torch.Tensor,
    groups: torch.Tensor,
    *,
    ridge: float | None = None,
    train_fraction: float = 0.5,
    seed: int = 0,
    standardize: bool | torch.Tensor = True,
) -> dict[str, Any]:
    """Fit a ridge probe on some episodes and score R² on the others.

    Args:
        features: ``[N, F]``.
        targets: ``[N, A]``.
        groups: episode id per sample ``[N]``.

    Keyword Args:
        ridge: λ (see :func:`fit_ridge`); ``None`` picks it by episode-grouped cross-validation
            on the fit episodes only (:func:`select_ridge`). Defaults to ``None``.
        train_fraction, seed: see :func:`episode_split`.
        standardize: which features are scaled by their std (see :func:`ridge_path`).

    Returns:
        ``r2_per_dim`` (list of A), ``r2_mean`` (over non-constant dims), ``num_train``,
        ``num_test``, ``train_episodes``, ``test_episodes``, ``ridge`` (the λ used) and
        ``ridge_selected`` (whether it was cross-validated).
    """
    train = episode_split(groups, train_fraction=train_fraction, seed=seed)
    selected = ridge is None
    if selected:
        ridge = select_ridge(
            features[train], targets[train], groups[train], standardize=standardize
        )
    weight, bias = fit_ridge(features[train], targets[train], ridge=ridge, standardize=standardize)
    r2 = r2_score(features[~train].double() @ weight + bias, targets[~train])
    return {
        "r2_per_dim": r2.tolist(),
        "r2_mean": float(r2.nanmean()) if (~r2.isnan()).any() else float("nan"),
        "num_train": int(train.sum()),
        "num_test": int((~train).sum()),
        "train_episodes": int(groups[train].unique().numel()),
        "test_episodes": int(groups[~train].unique().numel()),
        "ridge": ridge,
        "ridge_selected": selected,
    }


def action_probe(
    latents: WindowLatents,
    windows: TensorDictBase,
    *,
    ridge: float | None = None,
    train_fraction: float = 0.5,
    seed: int = 0,
) -> dict[str, Any]:
    """The ``"action_probe"`` entry of ``metrics.json``: k-gap latent means → segment targets.

    Args:
        latents: the encoded windows (adjacent means ``[W, n, K, d]`` are the features).
        windows: the window TensorDict; the target is the first of :data:`PROBE_TARGET_KEYS`
            present (``[W, n, A]``), split by ``episode``.

    Keyword Args:
        ridge, train_fraction, seed: see :func:`linear_probe`.

    Returns:
        ``status`` (``"ok"`` or ``"skipped"``), ``target``, ``note`` and the
        :func:`linear_probe` fields when ok.
    """
    target_key = next((k for k in PROBE_TARGET_KEYS if k in windows.keys()), None)
    if target_key is None:
        return {"status": "skipped", "target": None, "note": "the windows carry no actions"}
    features = latents.adjacent_loc()
    targets = windows.get(target_key).float()[:, : features.shape[1]]
    if targets.shape[:2] != features.shape[:2]:
        raise ValueError(
            f"{target_key!r} has shape {tuple(targets.shape)}; expected "
            f"[{features.shape[0]}, {features.shape[1]}, A] (one per k-gap segment)"
        )
    groups = windows.get(EPISODE_KEY)[:, None].expand(targets.shape[:2]).reshape(-1)
    if groups.unique().numel() < 2:
        return {
            "status": "skipped",
            "target": target_key,
            "note": "the windows come from fewer than 2 episodes: no episode split possible",
        }
    result = linear_probe(
        features.flatten(2).flatten(0, 1),
        targets.flatten(0, 1),
        groups,
        ridge=ridge,
        train_fraction=train_fraction,
        seed=seed,
    )
    what = (
        "summed action over each k-step segment"
        if target_key == "action_sum"
        else ("the synthetic agent's (row, col) displacement over each k-gap segment")
    )
    note = f"ridge probe from the flattened K·d mean to {what}; fit/score split by episode"
    return {"status": "ok", "target": target_key, "note": note, **result}
