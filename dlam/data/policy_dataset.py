"""Policy-training batches: action chunks, current frames, frame windows and latent labels.

A sample starts at a frame ``T`` of an episode ``[start, stop)`` with ``T + 1 < stop``. Chunk step
``h < H`` is valid when the pair ``(T+h, T+h+1)`` lies inside the episode (``T + h + 1 < stop``):
then both its action and its latent target exist. Invalid steps are marked in ``action_is_pad``
(True = padded) and hold the last valid action / a zero latent; the loss skips them. One mask for
both streams keeps the joint and the action-only policies trained on the same steps.

Batch keys (``[B]``)::

    ("observation", "image", <view>)   uint8   [B, 3, H_img, W_img]   frame T
    ("observation", "state")           float32 [B, S]                 when the dataset has states
    language_instruction               NonTensorStack of B str
    ("vla_action", "chunk")            float32 [B, H, A]
    action_is_pad                      bool    [B, H]
    ("frame_window", <view>)           uint8   [B, H+1, 3, H_img, W_img]   frames T … T+H (clamped
                                                                           to the episode's last
                                                                           frame); if requested
    ("latent_target", <view>)          float32 [B, H, K, d]           from precomputed labels
    episode, frame_index               int64   [B]                    episode id, frame offset T

Precomputed labels (``python -m dlam.recipes.label``) live next to the dataset::

    <dataset>.latents/
        labels.json                    format, version, dataset, views, K, d, encoder (path,
                                       variant, step), number of frames, gap, departures (from
                                       the paper's protocol), informativeness (per view),
                                       action_probe (per view), stats
                                       (what stats.safetensors was computed on)
        latents/                       a memory-mapped TensorDict, batch [N]
            latent_target/<view>.memmap  float32 [N, K, d]   row T = μ(T → min(T+gap, last))
            valid.memmap                 bool    [N]         False on each episode's last frame
        stats.safetensors              per-view latent statistics (``latent/<view>``; see
                                       :mod:`dlam.modules.normalization`)

Normalisation statistics (:meth:`PolicyChunkSampler.normalization_stats`): the actions and the
state over the sampler's start rows (its split), computed when a policy run starts; the latent
targets' from the labels' ``stats.safetensors`` (written at label time on the training split).
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import torch
from tensordict import NonTensorStack, TensorDict

from dlam.data.dataset import EpisodeDataset
from dlam.data.format import DatasetFormatError, write_json_atomic
from dlam.keys import (
    ACTION_CHUNK_KEY,
    ACTION_IS_PAD_KEY,
    EPISODE_KEY,
    FRAME_WINDOW_KEY,
    INDEX_KEY,
    INSTRUCTION_KEY,
    STATE_KEY,
    frame_window_key,
    image_key,
    latent_target_key,
)
from dlam.modules.normalization import (
    ACTION_FEATURE,
    STATE_FEATURE,
    FeatureStats,
    compute_feature_stats,
    latent_feature,
    load_stats,
    save_stats,
)

__all__ = [
    "FRAME_WINDOW_KEY",
    "LABELS_FORMAT",
    "LABELS_META",
    "LatentLabels",
    "PolicyChunkSampler",
    "default_labels_path",
    "episode_instruction",
    "frame_window_key",
]

#: ``labels.json["format"]`` of a latent-label directory.
LABELS_FORMAT = "dlam-latent-labels"
LABELS_VERSION = 1
#: The metadata file of a latent-label directory (what marks one).
LABELS_META = "labels.json"
_LABELS_DATA = "latents"
_LABELS_STATS = "stats.safetensors"
VALID_KEY = "valid"


def default_labels_path(dataset_path: str | os.PathLike) -> Path:
    """``<dataset>.latents``: where :mod:`dlam.recipes.label` writes by default."""
    path = Path(dataset_path)
    return path.with_name(path.name + ".latents")


def episode_instruction(record: Any) -> str:
    """The instruction of an episode record (its task name when none was stored)."""
    return record.instruction or record.task


@dataclass
class LatentLabels:
    """Precomputed per-frame latent means of a dataset (see the module docstring).

    Attributes:
        path: the label directory.
        meta: ``labels.json``.
        data: memory-mapped TensorDict ``[N]`` with ``("latent_target", view)`` and ``valid``.
    """

    path: Path
    meta: dict[str, Any]
    data: TensorDict

    @property
    def views(self) -> tuple[str, ...]:
        return tuple(self.meta["views"])

    @property
    def latent_shape(self) -> tuple[int, int]:
        """``(K, d)``."""
        return int(self.meta["num_latents"]), int(self.meta["latent_dim"])

    def latents(self, view: str) -> torch.Tensor:
        """float32 ``[N, K, d]`` of one view."""
        if view not in self.views:
            raise KeyError(f"labels at {self.path} have no view {view!r}; they hold {self.views}")
        return self.data.get(latent_target_key(view))

    @property
    def valid(self) -> torch.Tensor:
        """bool ``[N]``: whether row T has a pair T → T+1 inside its episode."""
        return self.data.get(VALID_KEY)

    @property
    def gap(self) -> int:
        """Frames between the source and the target of a label (1 when not recorded)."""
        return int(self.meta.get("gap", 1))

    def stats(self) -> dict[str, FeatureStats] | None:
        """``{"latent/<view>": FeatureStats}`` written with the labels, or ``None`` (labels of
        an older version)."""
        path = self.path / _LABELS_STATS
        return load_stats(path) if path.is_file() else None

    @classmethod
    def load(cls, path: str | os.PathLike) -> LatentLabels:
        """Open a label directory.

        Raises:
            DatasetFormatError: not a label directory, or an unknown version.
        """
        path = Path(path)
        meta_path = path / LABELS_META
        if not meta_path.is_file():
            raise DatasetFormatError(
                f"{path} holds no latent labels ({LABELS_META} missing); write them with "
                "python -m dlam.recipes.label checkpoint=... data_path=..."
            )
        meta = json.loads(meta_path.read_text())
        if meta.get("format") != LABELS_FORMAT or meta.get("version") != LABELS_VERSION:
            raise DatasetFormatError(
                f"{meta_path}: format {meta.get('format')!r} version {meta.get('version')!r}; "
                f"expected {LABELS_FORMAT!r} version {LABELS_VERSION}"
            )
        return cls(path, meta, TensorDict.load_memmap(path / _LABELS_DATA))

    @classmethod
    def write(
        cls,
        path: str | os.PathLike,
        latents: Mapping[str, torch.Tensor],
        valid: torch.Tensor,
        *,
        meta: Mapping[str, Any],
        stats: Mapping[str, FeatureStats] | None = None,
    ) -> LatentLabels:
        """Write labels (``latents[view]`` float ``[N, K, d]``, ``valid`` bool ``[N]``),
        ``labels.json`` (``meta`` plus format, version, views, K, d, N) and, when given, the
        per-feature ``stats`` (``stats.safetensors``); returns them opened."""
        path = Path(path)
        first = next(iter(latents.values()))
        data = TensorDict(
            {**{latent_target_key(v): z.float() for v, z in latents.items()}, VALID_KEY: valid},
            batch_size=[first.shape[0]],
        )
        path.mkdir(parents=True, exist_ok=True)
        data.memmap(path / _LABELS_DATA, existsok=True)
        if stats is not None:
            save_stats(path / _LABELS_STATS, stats)
        write_json_atomic(
            path / LABELS_META,
            {
                **dict(meta),
                "format": LABELS_FORMAT,
                "version": LABELS_VERSION,
                "views": list(latents),
                "num_latents": int(first.shape[1]),
                "latent_dim": int(first.shape[2]),
                "num_frames": int(first.shape[0]),
            },
        )
        return cls.load(path)


class PolicyChunkSampler:
    """Samples policy-training batches from an :class:`~dlam.data.EpisodeDataset`.

    Args:
        dataset: the dataset (must hold actions).

    Keyword Args:
        horizon (int): chunk length H.
        views (sequence of str): cameras to read (current frame and, if asked, windows).
        split (str or None): ``"train"``, ``"heldout"`` or ``None`` (all episodes).
        labels (LatentLabels, optional): precomputed latent means → ``("latent_target", view)``
            for every view of ``latent_views``.
        latent_views (sequence of str, optional): views whose labels are read. Defaults to
            ``views`` when ``labels`` are given, else none.
        frame_windows (bool): also write ``("frame_window", view)`` (for
            :class:`~dlam.envs.LatentTargetTransform`). Defaults to False.
        use_state (bool): write ``("observation", "state")`` when the dataset has states.
        seed (int): seed of the sampling generator.
    """

    def __init__(
        self,
        dataset: EpisodeDataset,
        *,
        horizon: int,
        views: Sequence[str],
        split: str | None = "train",
        labels: LatentLabels | None = None,
        latent_views: Sequence[str] | None = None,
        frame_windows: bool = False,
        use_state: bool = True,
        seed: int = 0,
    ) -> None:
        if horizon < 1:
            raise ValueError(f"horizon must be >= 1, got {horizon}")
        if not dataset.has_actions:
            raise ValueError(f"{dataset.path} holds no actions; policy training needs them")
        self.dataset = dataset
        self.horizon = horizon
        self.views = tuple(dataset.check_camera(v) for v in views)
        self.labels = labels
        self.latent_views = tuple(
            latent_views if latent_views is not None else (self.views if labels is not None else ())
        )
        if self.latent_views and labels is None:
            raise ValueError(f"latent_views {list(self.latent_views)} need labels")
        if labels is not None:
            if int(labels.meta["num_frames"]) != dataset.num_frames:
                raise ValueError(
                    f"labels at {labels.path} cover {labels.meta['num_frames']} frames; the "
                    f"dataset {dataset.path} has {dataset.num_frames}"
                )
            for view in self.latent_views:
                labels.latents(view)
        self.frame_windows = frame_windows
        self.split = split
        self.use_state = use_state and dataset.states is not None
        episodes = (
            dataset.episodes
            if split is None
            else [dataset.episodes[int(i)] for i in dataset.split(split)]
        )
        starts, stops, ids = [], [], []
        for record in episodes:
            if record.length < 2:
                continue
            t = torch.arange(record.start, record.stop - 1)
            starts.append(t)
            stops.append(torch.full_like(t, record.stop))
            ids.append(torch.full_like(t, record.id))
        if not starts:
            raise ValueError(
                f"{dataset.path} split {split!r} has no episode with two or more frames to sample"
            )
        self._t = torch.cat(starts)
        self._stop = torch.cat(stops)
        self._episode = torch.cat(ids)
        self.instructions = tuple(sorted({episode_instruction(r) for r in episodes}))
        self._instruction = {r.id: episode_instruction(r) for r in dataset.episodes}
        self.generator = torch.Generator().manual_seed(seed)

    def __len__(self) -> int:
        """Number of valid start frames."""
        return self._t.numel()

    @property
    def action_dim(self) -> int:
        return int(self.dataset.actions.shape[-1])

    @property
    def state_dim(self) -> int | None:
        return int(self.dataset.states.shape[-1]) if self.use_state else None

    def state_dict(self) -> dict[str, Any]:
        return {"generator": self.generator.get_state()}

    def normalization_stats(self) -> dict[str, FeatureStats]:
        """Statistics of every feature the sampler writes, for the actor's normalizer.

        ``action`` (``[A]``) and ``state`` (``[S]``, when used) over the sampler's start rows
        (every frame of its split's episodes but the last, the rows chunk targets and
        conditioning states come from); ``latent/<view>`` (``[K, d]``) from the labels'
        ``stats.safetensors``, or over the same rows of the labels when they hold none.
        """
        out = {ACTION_FEATURE: compute_feature_stats(self.dataset.actions[self._t].float())}
        if self.use_state:
            out[STATE_FEATURE] = compute_feature_stats(self.dataset.states[self._t].float())
        if self.latent_views:
            stored = self.labels.stats() or {}
            for view in self.latent_views:
                name = latent_feature(view)
                out[name] = stored.get(name) or compute_feature_stats(
                    self.labels.latents(view)[self._t]
                )
        return out

    def load_state_dict(self, state: Mapping[str, Any]) -> None:
        self.generator.set_state(state["generator"])

    def get(self, rows: torch.Tensor) -> TensorDict:
        """The batch of the start rows ``rows`` (int64 ``[B]`` indices into the valid starts)."""
        t, stop = self._t[rows], self._stop[rows]
        batch = t.shape[0]
        steps = t[:, None] + torch.arange(self.horizon)  # [B, H]
        is_pad = steps + 1 >= stop[:, None]
        action_rows = torch.minimum(steps, stop[:, None] - 2).clamp_min(t[:, None])
        out = TensorDict(
            {
                ACTION_CHUNK_KEY: self.dataset.actions[action_rows.flatten()]
                .view(batch, self.horizon, -1)
                .float(),
                ACTION_IS_PAD_KEY: is_pad,
                EPISODE_KEY: self._episode[rows],
                INDEX_KEY: t,
            },
            batch_size=[batch],
        )
        for view in self.views:
            frames = self.dataset.frames(view)
            out.set(image_key(view), frames[t])
            if self.frame_windows:
                window = torch.minimum(
                    t[:, None] + torch.arange(self.horizon + 1), stop[:, None] - 1
                )
                out.set(
                    frame_window_key(view),
                    frames[window.flatten()].view(batch, self.horizon + 1, *frames.shape[1:]),
                )
        for view in self.latent_views:
            z = self.labels.latents(view)[action_rows.flatten()].view(
                batch, self.horizon, *self.labels.latent_shape
            )
            out.set(latent_target_key(view), z.masked_fill(is_pad[..., None, None], 0.0))
        if self.use_state:
            out.set(STATE_KEY, self.dataset.states[t].float())
        out.set(
            INSTRUCTION_KEY,
            NonTensorStack(
                *(self._instruction[int(e)] for e in out[EPISODE_KEY]), batch_size=[batch]
            ),
        )
        return out

    def sample(self, batch_size: int) -> TensorDict:
        """A batch of ``batch_size`` uniformly drawn start frames (see the module docstring)."""
        rows = torch.randint(len(self), (batch_size,), generator=self.generator)
        return self.get(rows)
