"""Do a policy's latent labels carry the action? A ridge probe on the labelled pairs.

The labelling's decode gaps (:func:`dlam.eval.labelling.label_informativeness`) say whether the
decoder uses the latent; they read small where the labelled pairs barely move (a clean
demonstration's frames ten steps apart can be closer to each other than any decoder's
reconstruction). What a joint policy needs is that the label of a pair says what was done
between its frames. :func:`label_action_probe` measures that directly: a ridge regression
(:func:`dlam.eval.action_probe.linear_probe`) from each full-gap pair's mean
``μ(I_T → I_{T+gap})`` (``K·d`` features) to the summed action ``a_T + … + a_{T+gap−1}`` that
took frame ``T`` to frame ``T + gap``, fit on half of the episodes and scored (R² per action
dimension) on the others. R² near 0 means the label predicts the action no better than its mean.

``python -m dlam.eval.label_probe LABELS [LABELS ...]`` prints the probe of each view of
written labels (``labels.json``'s dataset must still be there);
:func:`~dlam.eval.labelling.label_dataset` records it in ``labels.json`` (``action_probe``).
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import torch

from dlam.data.policy_dataset import LABELS_META
from dlam.eval.action_probe import linear_probe

__all__ = [
    "CONTROLS",
    "CONTROL_SIZE",
    "PROBE_TARGET",
    "action_probe_lines",
    "full_gap_rows",
    "label_action_probe",
    "labels_action_probe",
    "main",
    "pooled_frames",
]

#: What the probe's target is, as ``labels.json`` records it.
PROBE_TARGET = "summed action over each labelled pair's gap (a_T + … + a_{T+gap−1})"
#: The side of the average-pooled frames the controls read (``3 · 8²`` = 192 features).
CONTROL_SIZE = 8
#: The controls, probes of the same target from other features: the source frame alone (how
#: much of the action the scene predicts), the difference of the pair's frames, and the source
#: frame with the label (what the label adds to what the policy sees). Their pixels enter the
#: ridge unscaled (one unit for all; a pixel that barely changes on the fit episodes is not
#: magnified), the label's features scaled by their std as in the label's own probe.
CONTROLS = ("source_frame", "frame_difference", "source_frame_and_label")


def full_gap_rows(episodes: Sequence[Any], gap: int) -> tuple[torch.Tensor, torch.Tensor]:
    """Every full-gap pair ``(T, T + gap)`` inside the episodes.

    Args:
        episodes: episode records with ``start``, ``stop`` (exclusive) and ``id``.
        gap: frames between source and target (≥ 1).

    Returns:
        ``(rows, episode ids)``, int64 ``[P]`` each, in frame order.

    Raises:
        ValueError: ``gap < 1``.
    """
    if gap < 1:
        raise ValueError(f"gap must be >= 1, got {gap}")
    rows = [torch.arange(r.start, max(r.start, r.stop - gap)) for r in episodes]
    ids = [torch.full_like(t, r.id) for t, r in zip(rows, episodes, strict=True)]
    empty = torch.zeros(0, dtype=torch.int64)
    return torch.cat(rows or [empty]), torch.cat(ids or [empty])


def label_action_probe(
    features: torch.Tensor,
    actions: torch.Tensor,
    rows: torch.Tensor,
    episodes: torch.Tensor,
    gap: int,
    *,
    seed: int = 0,
    standardize: bool | torch.Tensor = True,
) -> dict[str, Any]:
    """Ridge probe from one feature vector per full-gap pair to the actions between its frames.

    Args:
        features: ``[P, ...]``, one per pair (flattened): its label ``μ(I_T → I_{T+gap})``, or a
            control's pixels.
        actions: the dataset's actions ``[N, A]`` (action ``t`` taken at frame ``t``).
        rows: source rows ``[P]`` of the pairs (``T + gap`` inside ``T``'s episode).
        episodes: the episode of each pair ``[P]`` (the fit/score split is by episode).
        gap: frames from source to target.

    Keyword Args:
        seed: seed of the episode split.
        standardize: which (flattened) features the ridge scales by their std (see
            :func:`~dlam.eval.action_probe.ridge_path`): all for a label, none for pixels.

    Returns:
        :func:`~dlam.eval.action_probe.linear_probe`'s fields (``r2_mean``, ``r2_per_dim``,
        ``num_train``, ``num_test``, ``ridge``, ...).

    Raises:
        ValueError: the shapes disagree or a pair's target lies past the actions.
    """
    if features.shape[0] != rows.shape[0]:
        raise ValueError(f"{features.shape[0]} feature rows for {rows.shape[0]} pairs")
    if rows.numel() and int(rows.max()) + gap > actions.shape[0]:
        raise ValueError(f"a pair of gap {gap} from row {int(rows.max())} ends past the actions")
    summed = torch.cat(
        [actions.new_zeros(1, actions.shape[1]).double(), actions.double().cumsum(0)]
    )
    targets = summed[rows + gap] - summed[rows]
    return linear_probe(features.flatten(1), targets, episodes, seed=seed, standardize=standardize)


def pooled_frames(
    frames: torch.Tensor, size: int = CONTROL_SIZE, chunk: int = 4096
) -> torch.Tensor:
    """Every frame average-pooled to ``size × size`` (the controls' features), float32
    ``[N, 3 · size²]``, from uint8 ``[N, 3, H, W]`` read ``chunk`` frames at a time."""
    out = [
        torch.nn.functional.adaptive_avg_pool2d(frames[i : i + chunk].float() / 255, size)
        for i in range(0, frames.shape[0], chunk)
    ]
    return torch.cat(out).flatten(1)


def labels_action_probe(
    latents: dict[str, torch.Tensor],
    actions: torch.Tensor | None,
    episode_records: Sequence[Any],
    gap: int,
    *,
    pooled: dict[str, torch.Tensor] | None = None,
    seed: int = 0,
) -> dict[str, Any]:
    """``labels.json["action_probe"]``: :func:`label_action_probe` of every view's labels and,
    with ``pooled`` frames, of its controls (:data:`CONTROLS`).

    Args:
        latents: ``{view: [N, K, d]}``.
        actions: ``[N, A]``, or ``None`` (action-free video: skipped).
        episode_records: the dataset's episodes (``start``, ``stop``, ``id``).
        gap: the labels' gap.

    Keyword Args:
        pooled: ``{view: [N, F]}``, every frame's :func:`pooled_frames`, for the controls
            (none without).
        seed: seed of the episode split.

    Returns:
        ``gap``, ``target``, ``seed``, ``status`` (``"ok"`` / ``"skipped"`` with a ``note``) and
        ``views``: ``{view: probe}``, each probe with ``controls``: ``{control: {r2_mean,
        r2_per_dim}}``.
    """
    out: dict[str, Any] = {"gap": gap, "target": PROBE_TARGET, "seed": seed}
    if actions is None:
        return {**out, "status": "skipped", "note": "the dataset holds no actions"}
    rows, episodes = full_gap_rows(episode_records, gap)
    if episodes.unique().numel() < 2:
        note = "full-gap pairs in fewer than 2 episodes: no episode split possible"
        return {**out, "status": "skipped", "note": note}

    def probe(features: torch.Tensor, standardize: bool | torch.Tensor = True) -> dict[str, Any]:
        return label_action_probe(
            features, actions, rows, episodes, gap, seed=seed, standardize=standardize
        )

    views = {}
    for view, z in latents.items():
        label = z[rows].flatten(1)
        views[view] = probe(label)
        if pooled is not None:
            pixels = pooled[view]
            # pixels keep their common unit (see ridge_path), the label's features are scaled
            mixed = torch.cat([torch.zeros(pixels.shape[1]), torch.ones(label.shape[1])]).bool()
            controls = {
                "source_frame": (pixels[rows], False),
                "frame_difference": (pixels[rows + gap] - pixels[rows], False),
                "source_frame_and_label": (torch.cat([pixels[rows], label], 1), mixed),
            }
            views[view]["controls"] = {
                name: {k: v for k, v in probe(*x).items() if k in ("r2_mean", "r2_per_dim")}
                for name, x in controls.items()
            }
    return {**out, "status": "ok", "views": views}


def action_probe_lines(meta: dict[str, Any]) -> list[str]:
    """One printed line per view of ``labels.json["action_probe"]``."""
    probe = meta.get("action_probe")
    if probe is None:
        return ["action probe: not measured (labels written before it was recorded)"]
    if probe.get("status") != "ok":
        return [f"action probe: {probe.get('status')} ({probe.get('note', '')})"]
    lines = []
    for view, v in probe["views"].items():
        per_dim = ", ".join(f"{r:.3f}" for r in v["r2_per_dim"])
        line = (
            f"{view} (gap {probe['gap']}): action probe R² {v['r2_mean']:.3f} on "
            f"{v['test_episodes']} held-out episodes (per action dimension {per_dim})"
        )
        controls = v.get("controls", {})
        if controls:
            line += f"; controls ({CONTROL_SIZE}×{CONTROL_SIZE}-pooled frames): " + ", ".join(
                f"{name.replace('_', ' ')} {c['r2_mean']:.3f}" for name, c in controls.items()
            )
        lines.append(line)
    return lines


def _labels_folders(root: Path) -> list[Path]:
    """``root`` when it holds labels, else every labels folder below it, sorted."""
    if (root / LABELS_META).is_file():
        return [root]
    return sorted(path.parent for path in root.rglob(LABELS_META))


def main(argv: Sequence[str] | None = None) -> None:
    """Print the action probe of each view of each labels folder (read, not written)."""
    from dlam.data import EpisodeDataset
    from dlam.data.policy_dataset import LatentLabels

    parser = argparse.ArgumentParser(prog="python -m dlam.eval.label_probe", description=__doc__)
    parser.add_argument(
        "labels", nargs="+", type=Path, help="labels folders, or folders to search for them"
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of the episode split")
    args = parser.parse_args(argv)
    folders = [folder for root in args.labels for folder in _labels_folders(root)]
    if not folders:
        parser.error(f"no labels ({LABELS_META}) in {[str(p) for p in args.labels]}")
    pooled: dict[tuple[str, str], torch.Tensor] = {}  # the labellings of one dataset share it
    for folder in folders:
        labels = LatentLabels.load(folder)
        dataset = EpisodeDataset.load(labels.meta["dataset"])
        latents = {view: labels.latents(view) for view in labels.views}
        for view in labels.views:
            key = (str(dataset.path), view)
            if key not in pooled:
                pooled[key] = pooled_frames(dataset.frames(view))
        probe = labels_action_probe(
            latents,
            dataset.actions,
            dataset.episodes,
            labels.gap,
            pooled={view: pooled[(str(dataset.path), view)] for view in labels.views},
            seed=args.seed,
        )
        encoder = labels.meta.get("encoder", {})
        print(f"{folder}: {encoder.get('variant')} encoder {encoder.get('path')}")
        for line in action_probe_lines({"action_probe": probe}):
            print(f"  {line}")


if __name__ == "__main__":
    main()
