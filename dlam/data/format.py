"""On-disk layout of a dlam episode dataset: names, episode records and the metadata file.

A dataset is one directory::

    <path>/
        metadata.json                      format, version, tasks, cameras, resolution, fps,
                                           stored keys, split settings, episode table,
                                           render (simulator sources; see below)
        frames/                            a memory-mapped TensorDict (``TensorDict.load_memmap``)
            meta.json                      batch size [N]
            observation/image/<camera>.memmap    uint8   [N, 3, H, W]
            observation/state.memmap             float32 [N, S]    (when states were given)
            action.memmap                        float32 [N, A]    (when actions were given)
            episode.memmap                       int64   [N]       episode id of each frame
            step.memmap                          int64   [N]       frame index inside its episode

The frames of all episodes are concatenated in episode order; the episode table gives each
episode's ``start`` offset and ``length``. While a writer runs, the dataset lives in
``<path>.incomplete/`` with ``"complete": false`` in its metadata and the episode table growing
one JSON line per episode in ``episodes.jsonl``; closing the writer moves the table into the
metadata and renames the directory to ``<path>``, so a directory named ``<path>`` is never
half-written.

``metadata["render"]`` (written by the simulator sources; absent in older datasets and in
imports) records what the images depend on, read back from the built env by the simulator's
describe function (:func:`dlam.envs.metaworld.describe_metaworld_render`,
:func:`dlam.envs.libero.describe_libero_render`,
:func:`dlam.envs.robosuite.describe_robosuite_render`)::

    {"simulator": "metaworld" | "libero" | "robosuite",
     "preset": the env preset collected under (a name, not compared) or null,
     "cameras": {<camera>: {"position": [3], "quaternion": [4] (w, x, y, z), "fovy": float,
                            "body": str, "flipped": bool, "resolution": [H, W]}},
     "settings": {"shadows": bool, ... the simulator's other pixel-changing switches},
     "task": the task whose env the cameras were read from,
     "task_poses": {<task>: {<camera>: {"position", "quaternion", "fovy", "body"}}}
                   (only tasks whose scene places a camera elsewhere; absent when none does)}

:func:`render_differences` compares two of them field by field.
"""

from __future__ import annotations

import json
import os
import re
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from tensordict.utils import NestedKey

__all__ = [
    "DATASET_FORMAT",
    "DATASET_VERSION",
    "FRAMES_DIR",
    "INCOMPLETE_SUFFIX",
    "METADATA_FILE",
    "POSE_FIELDS",
    "PROGRESS_FILE",
    "RENDER_TOLERANCE",
    "SPLITS",
    "STEP_KEY",
    "DatasetFormatError",
    "EpisodeRecord",
    "IncompleteDatasetError",
    "incomplete_path",
    "key_filename",
    "normalize_resolution",
    "read_metadata",
    "render_differences",
    "validate_camera_name",
    "write_json_atomic",
]

#: Value of ``metadata["format"]`` that marks a dlam episode dataset.
DATASET_FORMAT = "dlam-episodes"
#: Current layout version, ``metadata["version"]``.
DATASET_VERSION = 1
#: Name of the metadata file inside a dataset directory.
METADATA_FILE = "metadata.json"
#: Episode table of an unfinished dataset, one JSON record per line (removed on close).
PROGRESS_FILE = "episodes.jsonl"
#: Sub-directory holding the memory-mapped TensorDict of all frames.
FRAMES_DIR = "frames"
#: Suffix of the directory a writer fills before it renames it on close.
INCOMPLETE_SUFFIX = ".incomplete"
#: Names a split can take in the episode table.
SPLITS = ("train", "heldout")
#: Per-frame index of the frame inside its episode ``int64 [N]``.
STEP_KEY = "step"

_CAMERA_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_-]*$")


class DatasetFormatError(ValueError):
    """A directory is not a (complete, readable) dlam episode dataset."""


class IncompleteDatasetError(DatasetFormatError):
    """A dataset whose writer has not finished (it can be resumed)."""


@dataclass(frozen=True)
class EpisodeRecord:
    """One row of the episode table.

    Attributes:
        id (int): episode id, equal to its row in the table and to the per-frame ``episode``.
        task (str): task name (used to stratify the split).
        start (int): offset of the episode's first frame in the concatenated frames.
        length (int): number of frames ``T``.
        success (bool | None): whether the episode succeeded; ``None`` when unknown.
        split (str | None): ``"train"`` or ``"heldout"``; ``None`` until the writer closes.
        source (str | None): where the episode came from (file, rollout id).
        instruction (str | None): language instruction, when known.
    """

    id: int
    task: str
    start: int
    length: int
    success: bool | None = None
    split: str | None = None
    source: str | None = None
    instruction: str | None = None

    @property
    def stop(self) -> int:
        """Offset one past the episode's last frame."""
        return self.start + self.length

    def to_json(self) -> dict[str, Any]:
        """The record as a JSON-serialisable dict."""
        return asdict(self)


def incomplete_path(path: str | os.PathLike) -> Path:
    """``<path>.incomplete``: where a writer puts a dataset until it closes."""
    path = Path(path)
    return path.with_name(path.name + INCOMPLETE_SUFFIX)


def normalize_resolution(resolution: int | tuple[int, int] | list[int]) -> tuple[int, int]:
    """Turns ``64`` or ``(64, 64)`` into ``(H, W)``, rejecting non-positive sizes."""
    if isinstance(resolution, int):
        resolution = (resolution, resolution)
    resolution = tuple(int(r) for r in resolution)
    if len(resolution) != 2 or min(resolution) <= 0:
        raise ValueError(f"resolution must be a positive int or (H, W), got {resolution!r}.")
    return resolution


def validate_camera_name(camera: str) -> str:
    """Checks that ``camera`` is usable as a key and a file name (letters, digits, ``_``, ``-``)."""
    if not isinstance(camera, str) or not _CAMERA_NAME.match(camera):
        raise ValueError(
            f"Camera name {camera!r} is not allowed: use letters, digits, '_' and '-' "
            "(starting with a letter or digit)."
        )
    return camera


def key_filename(frames_dir: Path, key: NestedKey) -> Path:
    """The ``.memmap`` file of ``key`` inside a memory-mapped TensorDict directory."""
    parts = (key,) if isinstance(key, str) else tuple(key)
    return frames_dir.joinpath(*parts[:-1], f"{parts[-1]}.memmap")


def write_json_atomic(path: Path, content: dict[str, Any]) -> None:
    """Writes ``content`` to ``path`` through a temporary file and a rename."""
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "w") as f:
        json.dump(content, f, indent=1)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def read_metadata(path: str | os.PathLike) -> dict[str, Any]:
    """Reads and checks ``metadata.json`` of a finished dataset.

    Args:
        path (str or PathLike): the dataset directory.

    Returns:
        The metadata dict.

    Raises:
        IncompleteDatasetError: the writer of this dataset has not finished (``path`` is missing
            but ``<path>.incomplete`` exists, or the metadata says ``"complete": false``).
        DatasetFormatError: ``path`` is not a directory, has no metadata, or holds another format
            or version.
    """
    path = Path(path)
    pending = incomplete_path(path)
    if not path.exists():
        if pending.exists():
            raise IncompleteDatasetError(
                f"Dataset {path} is incomplete: its writer stopped before closing and left "
                f"{pending}. Resume it with EpisodeDatasetWriter({str(path)!r}, ..., resume=True) "
                "(or rerun the collection recipe, which resumes), or delete the directory."
            )
        raise DatasetFormatError(f"No dataset at {path}: the directory does not exist.")
    meta_file = path / METADATA_FILE
    if not path.is_dir() or not meta_file.is_file():
        raise DatasetFormatError(
            f"{path} is not a dlam episode dataset: {METADATA_FILE} is missing."
        )
    try:
        with open(meta_file) as f:
            metadata = json.load(f)
    except json.JSONDecodeError as err:
        raise DatasetFormatError(f"{meta_file} is not valid JSON: {err}.") from err
    if not isinstance(metadata, dict) or metadata.get("format") != DATASET_FORMAT:
        found = metadata.get("format") if isinstance(metadata, dict) else type(metadata).__name__
        raise DatasetFormatError(
            f"{meta_file} has format {found!r}, expected {DATASET_FORMAT!r}: "
            "not a dlam episode dataset."
        )
    if metadata.get("version") != DATASET_VERSION:
        raise DatasetFormatError(
            f"{meta_file} has version {metadata.get('version')!r}; this dlam reads version "
            f"{DATASET_VERSION}."
        )
    if not metadata.get("complete", False):
        raise IncompleteDatasetError(
            f"Dataset {path} is incomplete (its metadata says complete=false): its writer "
            "stopped before closing. Resume the writer with resume=True, or delete it."
        )
    return metadata


#: Absolute tolerance when comparing recorded numbers (positions, quaternions, fovy).
RENDER_TOLERANCE = 1e-6
#: The fields of a camera's entry that its scene fixes (a task's scene may move a camera).
POSE_FIELDS: tuple[str, ...] = ("position", "quaternion", "fovy", "body")
#: Fields of a render description that name it rather than change pixels (not compared).
_NAMING_FIELDS = frozenset({"preset"})


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, bool) or isinstance(b, bool) or isinstance(a, str) or isinstance(b, str):
        return a == b
    if isinstance(a, int | float) and isinstance(b, int | float):
        return abs(float(a) - float(b)) <= RENDER_TOLERANCE
    if isinstance(a, list | tuple) and isinstance(b, list | tuple):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, Mapping) and isinstance(b, Mapping):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    return a == b


def render_differences(
    trained: Mapping[str, Any],
    evaluated: Mapping[str, Any],
    cameras: Sequence[str],
    *,
    labels: tuple[str, str] = ("trained", "evaluation"),
) -> list[str]:
    """The fields in which two render descriptions differ, for the cameras a policy reads.

    Compared: ``simulator``, every entry of ``settings`` (of either side) and, per camera of
    ``cameras``, every field the evaluation's entry has (a field it lacks, e.g. LIBERO's
    scene-fixed pose when the evaluation is described from its preset, is not compared).
    ``preset`` only names a description and is not compared.

    Args:
        trained: the render description of the training data (``metadata["render"]``).
        evaluated: the description of the env the evaluation builds.
        cameras: the cameras the policy reads.

    Keyword Args:
        labels: the names of the two sides in the messages. Defaults to
            ``("trained", "evaluation")``.

    Returns:
        ``"<field>: trained <value> vs evaluation <value>"`` per difference, in a fixed order
        (empty when they match).
    """
    lines = []

    def differ(name: str, a: Any, b: Any) -> None:
        if not _same(a, b):
            lines.append(f"{name}: {labels[0]} {a!r} vs {labels[1]} {b!r}")

    missing = "(not recorded)"
    for key in ("simulator",):
        differ(key, trained.get(key, missing), evaluated.get(key, missing))
    settings_a, settings_b = trained.get("settings", {}), evaluated.get("settings", {})
    for key in sorted(set(settings_a) | set(settings_b)):
        differ(f"settings.{key}", settings_a.get(key, missing), settings_b.get(key, missing))
    cams_a, cams_b = trained.get("cameras", {}), evaluated.get("cameras", {})
    for camera in cameras:
        if camera not in cams_a or camera not in cams_b:
            differ(f"cameras.{camera}", cams_a.get(camera, missing), cams_b.get(camera, missing))
            continue
        for field in cams_b[camera]:
            if field not in _NAMING_FIELDS:
                differ(
                    f"cameras.{camera}.{field}",
                    cams_a[camera].get(field, missing),
                    cams_b[camera][field],
                )
    return lines
