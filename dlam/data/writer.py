"""Episode-by-episode writer of a dlam episode dataset (layout in :mod:`dlam.data.format`)."""

from __future__ import annotations

import json
import logging
import os
import shutil
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import torch
from tensordict import MemoryMappedTensor, TensorDict
from tensordict.utils import NestedKey

from dlam.data.format import (
    DATASET_FORMAT,
    DATASET_VERSION,
    FRAMES_DIR,
    METADATA_FILE,
    POSE_FIELDS,
    PROGRESS_FILE,
    STEP_KEY,
    DatasetFormatError,
    EpisodeRecord,
    incomplete_path,
    key_filename,
    normalize_resolution,
    render_differences,
    validate_camera_name,
    write_json_atomic,
)
from dlam.data.splits import assign_splits, check_heldout_fraction
from dlam.keys import ACTION_KEY, EPISODE_KEY, STATE_KEY, image_key

__all__ = ["EpisodeDatasetWriter"]

logger = logging.getLogger(__name__)

ArrayLike = torch.Tensor | np.ndarray
# Metadata entries derived from the progress file while a dataset is incomplete.
_FROM_PROGRESS = ("episodes", "tasks", "num_frames")


def _as_tensor(value: ArrayLike, dtype: torch.dtype, name: str) -> torch.Tensor:
    if isinstance(value, np.ndarray):
        value = torch.from_numpy(value)
    if not isinstance(value, torch.Tensor):
        raise TypeError(
            f"{name} must be a torch.Tensor or numpy array, got {type(value).__name__}."
        )
    return value.detach().to(device="cpu", dtype=dtype).contiguous()


class EpisodeDatasetWriter:
    """Writes episodes one at a time into a dataset directory, resumably.

    Frames are appended to one growing ``.memmap`` file per key inside ``<path>.incomplete/``;
    after each episode the files are flushed to disk and the metadata (episode table so far) is
    rewritten atomically. :meth:`close` assigns the train/held-out split, writes the TensorDict
    memmap metadata (no copy of the frames) and renames the directory to ``path``. A writer that
    dies leaves ``<path>.incomplete/``, which :func:`dlam.data.load_dataset` refuses and
    ``EpisodeDatasetWriter(path, resume=True)`` continues after the last complete episode.

    Args:
        path (str or PathLike): the dataset directory to produce.

    Keyword Args:
        cameras (sequence of str, optional): camera names; each episode gives frames for exactly
            these. Required unless resuming.
        resolution (int or (int, int), optional): frame size ``H`` (square) or ``(H, W)``.
            Required unless resuming.
        fps (float, optional): frame rate of the stored frames. Required unless resuming.
        heldout_fraction (float, optional): fraction of episodes held out, stratified per task.
            Defaults to ``0.1``.
        split_seed (int, optional): seed of the split. Defaults to ``0``.
        resume (bool, optional): continue ``<path>.incomplete/`` if it exists (the given
            cameras, resolution and fps must match it). Defaults to ``False``.
        overwrite (bool, optional): replace an existing dataset at ``path`` once this one is
            closed, and discard a leftover ``<path>.incomplete/`` when not resuming.
            Defaults to ``False``.
        info (dict, optional): free-form JSON-serialisable provenance stored as
            ``metadata["info"]``.

    Examples:
        >>> with EpisodeDatasetWriter(path, cameras=["corner2"], resolution=64, fps=80) as w:
        ...     w.add_episode({"corner2": frames}, task="reach", actions=actions)
    """

    def __init__(
        self,
        path: str | os.PathLike,
        *,
        cameras: Sequence[str] | None = None,
        resolution: int | tuple[int, int] | None = None,
        fps: float | None = None,
        heldout_fraction: float = 0.1,
        split_seed: int = 0,
        resume: bool = False,
        overwrite: bool = False,
        info: Mapping[str, Any] | None = None,
    ) -> None:
        split = {"heldout_fraction": check_heldout_fraction(heldout_fraction), "seed": split_seed}
        self.path = Path(path)
        self._dir = incomplete_path(self.path)
        self._files: dict[str, Any] = {}
        self._closed = False
        if self.path.exists() and not overwrite:
            raise FileExistsError(
                f"Dataset {self.path} already exists; pass overwrite=True to replace it."
            )
        if self._dir.exists() and resume:
            self._meta = self._resume(cameras, resolution, fps)
        else:
            if self._dir.exists():
                if not overwrite:
                    raise FileExistsError(
                        f"{self._dir} holds an unfinished dataset; pass resume=True to continue "
                        "it or overwrite=True to discard it."
                    )
                shutil.rmtree(self._dir)
            self._meta = self._fresh(cameras, resolution, fps)
            self._dir.mkdir(parents=True)
        self._meta["split"] = split
        if info is not None:
            self._meta["info"] = dict(info)
        self._save_metadata()

    # -- set-up -------------------------------------------------------------------------------

    @staticmethod
    def _fresh(cameras, resolution, fps) -> dict[str, Any]:
        given = {"cameras": cameras, "resolution": resolution, "fps": fps}
        missing = [name for name, value in given.items() if value is None]
        if missing:
            raise ValueError(f"A new dataset needs {', '.join(missing)}.")
        cameras = [validate_camera_name(c) for c in cameras]
        if not cameras or len(set(cameras)) != len(cameras):
            raise ValueError(f"cameras must be a non-empty list of distinct names, got {cameras}.")
        if fps <= 0:
            raise ValueError(f"fps must be positive, got {fps!r}.")
        return {
            "format": DATASET_FORMAT,
            "version": DATASET_VERSION,
            "complete": False,
            "cameras": cameras,
            "resolution": list(normalize_resolution(resolution)),
            "fps": float(fps),
            "num_frames": 0,
            "keys": None,
            "tasks": [],
            "episodes": [],
            "info": {},
        }

    def _resume(self, cameras, resolution, fps) -> dict[str, Any]:
        meta_file = self._dir / METADATA_FILE
        try:
            with open(meta_file) as f:
                meta = json.load(f)
        except (OSError, json.JSONDecodeError) as err:
            raise DatasetFormatError(f"Cannot resume {self._dir}: {meta_file}: {err}") from err
        if meta.get("format") != DATASET_FORMAT or meta.get("version") != DATASET_VERSION:
            raise DatasetFormatError(
                f"Cannot resume {self._dir}: not a dlam episode dataset of version "
                f"{DATASET_VERSION}."
            )
        given = {
            "cameras": None if cameras is None else list(cameras),
            "resolution": None if resolution is None else list(normalize_resolution(resolution)),
            "fps": None if fps is None else float(fps),
        }
        for name, value in given.items():
            if value is not None and value != meta[name]:
                raise ValueError(
                    f"Cannot resume {self._dir} with {name}={value!r}: it was started with "
                    f"{name}={meta[name]!r}."
                )
        meta["episodes"] = _read_progress(self._dir / PROGRESS_FILE)
        meta["tasks"] = list(dict.fromkeys(e["task"] for e in meta["episodes"]))
        meta["num_frames"] = num_frames = sum(e["length"] for e in meta["episodes"])
        for spec in meta["keys"] or []:
            file = key_filename(self._dir / FRAMES_DIR, tuple(spec["key"]))
            row_bytes = _row_bytes(spec)
            size = file.stat().st_size if file.exists() else 0
            if size < num_frames * row_bytes:
                raise DatasetFormatError(
                    f"Cannot resume {self._dir}: {file} holds {size // row_bytes} frames, the "
                    f"episode table records {num_frames}."
                )
            # Drop whatever an interrupted add_episode appended after the last complete episode.
            os.truncate(file, num_frames * row_bytes)
        meta["complete"] = False
        logger.info(
            "Resuming %s after %d episodes (%d frames).",
            self._dir,
            len(meta["episodes"]),
            num_frames,
        )
        return meta

    # -- state --------------------------------------------------------------------------------

    @property
    def cameras(self) -> tuple[str, ...]:
        """The camera names of the dataset."""
        return tuple(self._meta["cameras"])

    @property
    def resolution(self) -> tuple[int, int]:
        """Frame size ``(H, W)``."""
        return tuple(self._meta["resolution"])

    @property
    def fps(self) -> float:
        """Frame rate of the stored frames."""
        return self._meta["fps"]

    @property
    def info(self) -> dict[str, Any]:
        """Free-form provenance, saved as ``metadata["info"]`` on close (may be updated)."""
        return self._meta["info"]

    @property
    def render(self) -> dict[str, Any] | None:
        """The render description of the frames (``metadata["render"]``; ``None`` until set).

        ``{"simulator", "preset", "cameras": {<camera>: {...}}, "settings": {...}}`` as the
        simulator's describe function returns it (e.g.
        :func:`dlam.envs.metaworld.describe_metaworld_render`).
        """
        return self._meta.get("render")

    def set_render(self, description: Mapping[str, Any], *, task: str | None = None) -> None:
        """Records the render description of the frames of ``task``'s env (saved at once).

        The first description is ``metadata["render"]`` (its task in ``render["task"]``). A
        later one must agree with it on everything but the camera poses (:data:`POSE_FIELDS`):
        the scene of another task may place a camera elsewhere (robosuite's PickPlaceCan bins),
        and such a task's poses go to ``render["task_poses"][task][camera]``. A task's poses
        must stay the same once recorded.

        Args:
            description: a JSON-serialisable render description; its ``cameras`` must be the
                dataset's cameras.

        Keyword Args:
            task: the task of the env described. Defaults to ``None``.

        Raises:
            ValueError: it describes other cameras than the dataset's, or it differs from the
                recorded description (a resumed dataset, an earlier episode) in a setting, a
                camera's flip or resolution, the preset, or a recorded pose of the same task
                (the message lists the differing fields).
        """
        description = json.loads(json.dumps(dict(description)))
        described = list(description.get("cameras", {}))
        if described != list(self.cameras):
            raise ValueError(
                f"The render description covers cameras {described}; the dataset's are "
                f"{list(self.cameras)}."
            )
        recorded = self.render
        if recorded is None:
            self._meta["render"] = {**description, "task": task}
            self._save_metadata()
            return
        task_poses = recorded.get("task_poses", {})
        own = task == recorded.get("task") or task in task_poses
        expected = json.loads(json.dumps(recorded))
        for camera, pose in task_poses.get(task, {}).items():
            expected["cameras"][camera].update(pose)
        if not own:  # a new task: its poses are its scene's, compared with nothing
            for camera, entry in expected["cameras"].items():
                theirs = description["cameras"][camera]
                entry.update({k: theirs[k] for k in POSE_FIELDS if k in theirs})
        differences = render_differences(
            expected, description, self.cameras, labels=("recorded", "this env")
        )
        if recorded.get("preset") != description.get("preset"):
            differences.insert(
                0,
                f"preset: recorded {recorded.get('preset')!r} vs this env "
                f"{description.get('preset')!r}",
            )
        if differences:
            raise ValueError(
                f"{self._dir} records another render description than this env's (task "
                f"{task!r}): " + "; ".join(differences) + " (resume with the settings the "
                "dataset was started with, or overwrite=True)."
            )
        if own:
            return

        def pose(entry: Mapping[str, Any]) -> dict[str, Any]:
            return {k: entry[k] for k in POSE_FIELDS if k in entry}

        moved = {
            camera: pose(entry)
            for camera, entry in description["cameras"].items()
            if render_differences(
                {"cameras": {camera: pose(recorded["cameras"][camera])}},
                {"cameras": {camera: pose(entry)}},
                [camera],
            )
        }
        if moved:
            recorded.setdefault("task_poses", {})[task] = moved
            self._save_metadata()

    @property
    def episodes(self) -> list[EpisodeRecord]:
        """The episodes written so far (splits are assigned on close)."""
        return [EpisodeRecord(**e) for e in self._meta["episodes"]]

    @property
    def sources(self) -> set[str]:
        """The ``source`` of every episode written so far, to skip them when resuming."""
        return {e["source"] for e in self._meta["episodes"] if e["source"] is not None}

    @property
    def num_frames(self) -> int:
        """Number of frames written so far."""
        return self._meta["num_frames"]

    # -- writing ------------------------------------------------------------------------------

    def _columns(
        self,
        frames: Mapping[str, ArrayLike],
        actions: ArrayLike | None,
        states: ArrayLike | None,
    ) -> dict[NestedKey, torch.Tensor]:
        """Validates one episode and returns its per-key tensors (episode/step excluded)."""
        if set(frames) != set(self.cameras):
            raise KeyError(
                f"Episode frames have cameras {sorted(frames)}, the dataset has "
                f"{list(self.cameras)}."
            )
        height, width = self.resolution
        columns: dict[NestedKey, torch.Tensor] = {}
        length = None
        for camera in self.cameras:
            value = frames[camera]
            if getattr(value, "dtype", None) not in (torch.uint8, np.uint8):
                raise TypeError(f"Frames of camera {camera!r} must be uint8, got {value.dtype}.")
            value = _as_tensor(value, torch.uint8, f"frames[{camera!r}]")
            if value.ndim != 4 or tuple(value.shape[1:]) != (3, height, width):
                raise ValueError(
                    f"Frames of camera {camera!r} must have shape [T, 3, {height}, {width}], got "
                    f"{list(value.shape)}; resize them first (the importers do)."
                )
            if length is not None and value.shape[0] != length:
                raise ValueError(
                    f"Cameras disagree on the episode length: {camera!r} has {value.shape[0]} "
                    f"frames, {self.cameras[0]!r} has {length}."
                )
            length = value.shape[0]
            columns[image_key(camera)] = value
        if not length:
            raise ValueError("An episode needs at least one frame, got 0.")
        for key, name, value in ((ACTION_KEY, "actions", actions), (STATE_KEY, "states", states)):
            if value is None:
                continue
            value = _as_tensor(value, torch.float32, name)
            if value.ndim != 2 or value.shape[0] != length:
                raise ValueError(
                    f"{name} must have shape [T={length}, D], got {list(value.shape)}."
                )
            columns[key] = value
        return columns

    def _check_keys(self, columns: dict[NestedKey, torch.Tensor]) -> None:
        specs = [
            {
                "key": _key_list(k),
                "dtype": str(v.dtype).removeprefix("torch."),
                "shape": list(v.shape[1:]),
            }
            for k, v in columns.items()
        ]
        specs += [
            {"key": [EPISODE_KEY], "dtype": "int64", "shape": []},
            {"key": [STEP_KEY], "dtype": "int64", "shape": []},
        ]
        if self._meta["keys"] is None:
            self._meta["keys"] = specs
            self._save_metadata()
            return
        expected = {tuple(s["key"]): s for s in self._meta["keys"]}
        got = {tuple(s["key"]): s for s in specs}
        if set(expected) != set(got):
            raise ValueError(
                f"Episode {len(self._meta['episodes'])} stores keys {sorted(got)}, earlier "
                f"episodes stored {sorted(expected)} (actions/states must be given for all "
                "episodes or none)."
            )
        for key, spec in got.items():
            if spec["shape"] != expected[key]["shape"]:
                raise ValueError(
                    f"Key {key} has per-frame shape {spec['shape']}, earlier episodes have "
                    f"{expected[key]['shape']}."
                )

    def add_episode(
        self,
        frames: Mapping[str, ArrayLike],
        *,
        task: str,
        actions: ArrayLike | None = None,
        states: ArrayLike | None = None,
        success: bool | None = None,
        instruction: str | None = None,
        source: str | None = None,
    ) -> int:
        """Appends one episode.

        Args:
            frames (dict of str to uint8 tensor): per camera, the frames ``[T, 3, H, W]``.

        Keyword Args:
            task (str): task name.
            actions (float tensor, optional): ``[T, A]``, action ``t`` taken at frame ``t``.
            states (float tensor, optional): ``[T, S]`` proprioceptive state of each frame.
            success (bool, optional): episode outcome, when known.
            instruction (str, optional): language instruction.
            source (str, optional): provenance (file path, rollout id); used to skip episodes
                already written when resuming.

        Returns:
            The id of the new episode.
        """
        if self._closed:
            raise RuntimeError(f"The writer of {self.path} is closed.")
        if not isinstance(task, str) or not task:
            raise ValueError(f"task must be a non-empty string, got {task!r}.")
        columns = self._columns(frames, actions, states)
        self._check_keys(columns)
        episode_id = len(self._meta["episodes"])
        length = next(iter(columns.values())).shape[0]
        columns[EPISODE_KEY] = torch.full((length,), episode_id, dtype=torch.int64)
        columns[STEP_KEY] = torch.arange(length, dtype=torch.int64)
        for key, value in columns.items():
            handle = self._handle(key)
            handle.write(memoryview(value.numpy()).cast("B"))
        for handle in self._files.values():
            handle.flush()
            os.fsync(handle.fileno())
        record = EpisodeRecord(
            id=episode_id,
            task=task,
            start=self._meta["num_frames"],
            length=length,
            success=None if success is None else bool(success),
            source=source,
            instruction=instruction,
        )
        with open(self._dir / PROGRESS_FILE, "a") as progress:
            progress.write(json.dumps(record.to_json()) + "\n")
            progress.flush()
            os.fsync(progress.fileno())
        self._meta["episodes"].append(record.to_json())
        if task not in self._meta["tasks"]:
            self._meta["tasks"].append(task)
        self._meta["num_frames"] += length
        return episode_id

    def _handle(self, key: NestedKey):
        name = "/".join(_key_list(key))
        if name not in self._files:
            file = key_filename(self._dir / FRAMES_DIR, key)
            file.parent.mkdir(parents=True, exist_ok=True)
            self._files[name] = open(file, "ab")
        return self._files[name]

    def _save_metadata(self) -> None:
        """Writes the metadata; while incomplete, the episode table lives in the progress file."""
        if self._meta["complete"]:
            write_json_atomic(self._dir / METADATA_FILE, self._meta)
        else:
            header = {k: v for k, v in self._meta.items() if k not in _FROM_PROGRESS}
            write_json_atomic(self._dir / METADATA_FILE, header)

    def _close_files(self) -> None:
        for handle in self._files.values():
            handle.close()
        self._files.clear()

    def close(self) -> Path:
        """Assigns the split, finalises the memmap TensorDict and renames to ``path``.

        Returns:
            The path of the finished dataset.
        """
        if self._closed:
            return self.path
        self._close_files()
        episodes = self._meta["episodes"]
        if not episodes:
            raise ValueError(f"No episodes were added to {self.path}; nothing to close.")
        split = self._meta["split"]
        names = assign_splits(
            [e["task"] for e in episodes],
            heldout_fraction=split["heldout_fraction"],
            seed=split["seed"],
        )
        for episode, name in zip(episodes, names, strict=True):
            episode["split"] = name
        frames_dir = self._dir / FRAMES_DIR
        num_frames = self._meta["num_frames"]
        tensors = {
            tuple(spec["key"]): MemoryMappedTensor.from_filename(
                str(key_filename(frames_dir, tuple(spec["key"]))),
                dtype=getattr(torch, spec["dtype"]),
                shape=torch.Size([num_frames, *spec["shape"]]),
            )
            for spec in self._meta["keys"]
        }
        # The tensors already live at their memmap paths: this writes meta.json only.
        TensorDict(tensors, batch_size=[num_frames]).memmap_(prefix=frames_dir)
        self._meta["complete"] = True
        self._save_metadata()
        (self._dir / PROGRESS_FILE).unlink()
        if self.path.exists():
            shutil.rmtree(self.path)
        os.replace(self._dir, self.path)
        self._closed = True
        logger.info(
            "Wrote %s: %d episodes, %d frames (%d held out).",
            self.path,
            len(episodes),
            num_frames,
            names.count("heldout"),
        )
        return self.path

    def __enter__(self) -> EpisodeDatasetWriter:
        return self

    def abort(self, reason: str = "an error") -> None:
        """Stops writing without finishing: ``<path>.incomplete/`` stays for ``resume=True``."""
        if self._closed:
            return
        self._close_files()
        self._closed = True
        logger.warning(
            "Writer of %s stopped by %s after %d episodes; %s is left for resume=True.",
            self.path,
            reason,
            len(self._meta["episodes"]),
            self._dir,
        )

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is None:
            self.close()
        else:
            self.abort(exc_type.__name__)


def _read_progress(file: Path) -> list[dict[str, Any]]:
    """Episode records of an unfinished dataset; drops a torn last line (and truncates it)."""
    if not file.exists():
        return []
    raw = file.read_bytes()
    complete = raw[: raw.rfind(b"\n") + 1]
    if len(complete) != len(raw):
        os.truncate(file, len(complete))
    records = [json.loads(line) for line in complete.decode().splitlines()]
    for position, record in enumerate(records):
        if record["id"] != position:
            raise DatasetFormatError(
                f"{file}: episode {position} is recorded with id {record['id']}."
            )
    return records


def _key_list(key: NestedKey) -> list[str]:
    return [key] if isinstance(key, str) else list(key)


def _row_bytes(spec: Mapping[str, Any]) -> int:
    itemsize = torch.empty((), dtype=getattr(torch, spec["dtype"])).element_size()
    return int(np.prod(spec["shape"], dtype=np.int64)) * itemsize
