"""Pretraining checkpoints: safetensors weights, a ``weights_only`` trainer state, the config.

Layout of a run's checkpoints::

    <output_dir>/checkpoints/
        latest                      text: the directory name of the newest checkpoint
        step_00001000/
            model.safetensors       the DLAMLoss state dict: encoder, decoder, ρ (``rho_raw``),
                                    VQ codebook; metadata {"format", "variant", "step"}
            trainer.pt              optimizer, scheduler, step, RNG states, data stream, meter
                                    (read with ``torch.load(weights_only=True)``)
            config.json             the resolved run config, variant, model config, loss options
            manifest.json           format, version, step, byte size and SHA-256 of each file

A checkpoint is written into a hidden temporary directory that is renamed into place once every
file (``manifest.json`` last) is on disk, then ``latest`` is replaced atomically; a killed run
never leaves a half-written ``step_*`` directory or a ``latest`` pointing at one. Reading checks
the manifest first, so a truncated, corrupt or foreign checkpoint is refused with a
:class:`CheckpointError` that says which file is wrong.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import torch
from safetensors import SafetensorError, safe_open
from safetensors.torch import load_model, save_model
from torch import nn

__all__ = [
    "CHECKPOINT_FORMAT",
    "CHECKPOINT_VERSION",
    "CheckpointError",
    "CheckpointManager",
    "capture_rng_state",
    "load_trainer_state",
    "load_weights",
    "read_checkpoint_config",
    "resolve_checkpoint",
    "restore_rng_state",
    "save_checkpoint",
    "weights_digest",
    "weights_file_sha256",
]

#: ``manifest.json["format"]`` of a dlam pretraining checkpoint.
CHECKPOINT_FORMAT = "dlam-pretrain-checkpoint"
#: The layout version this code writes and reads.
CHECKPOINT_VERSION = 1
WEIGHTS_FILE = "model.safetensors"
STATE_FILE = "trainer.pt"
CONFIG_FILE = "config.json"
MANIFEST_FILE = "manifest.json"
LATEST_FILE = "latest"
CHECKPOINTS_DIR = "checkpoints"
_PREFIX = "step_"
_TMP_PREFIX = ".tmp-"


class CheckpointError(RuntimeError):
    """A checkpoint is missing, truncated, corrupt, foreign or does not fit the model."""


# -- small file helpers -------------------------------------------------------------------------


def _sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with path.open("rb") as f:
        for block in iter(lambda: f.read(1 << 22), b""):
            digest.update(block)
    return digest.hexdigest()


def weights_digest(module: nn.Module) -> str:
    """The sha256 (hex) of ``module``'s state dict: each entry's name, dtype, shape and bytes, in
    name order. Equal for equal weights whatever file or device holds them, so that a model
    trained again in another session can be checked to be the same model."""
    digest = hashlib.sha256()
    for name, tensor in sorted(module.state_dict().items()):
        value = tensor.detach().cpu().contiguous()
        digest.update(f"{name}|{value.dtype}|{list(value.shape)}\n".encode())
        digest.update(value.reshape(-1).view(torch.uint8).numpy().tobytes())
    return digest.hexdigest()


def _fsync(path: Path) -> None:
    with path.open("rb") as f:
        os.fsync(f.fileno())


def _write_text_atomic(path: Path, text: str) -> None:
    tmp = path.with_name(f"{_TMP_PREFIX}{path.name}")
    tmp.write_text(text)
    _fsync(tmp)
    os.replace(tmp, path)


def _json_dump(path: Path, content: Mapping[str, Any]) -> None:
    path.write_text(json.dumps(content, indent=2, sort_keys=True, default=str) + "\n")


# -- RNG ------------------------------------------------------------------------------------------


def capture_rng_state() -> dict[str, Any]:
    """The torch CPU and CUDA generator states, as tensors ``weights_only`` loading accepts."""
    state: dict[str, Any] = {"torch": torch.get_rng_state()}
    if torch.cuda.is_available() and torch.cuda.is_initialized():
        state["cuda"] = torch.cuda.get_rng_state_all()
    return state


def restore_rng_state(state: Mapping[str, Any]) -> None:
    """Undo :func:`capture_rng_state` (CUDA states only where this process has GPUs)."""
    torch.set_rng_state(state["torch"])
    if "cuda" in state and torch.cuda.is_available():
        torch.cuda.set_rng_state_all(state["cuda"])


# -- writing --------------------------------------------------------------------------------------


def _check_finite_weights(module: nn.Module, step: int) -> None:
    bad = [
        name
        for name, tensor in module.state_dict().items()
        if tensor.is_floating_point() and not torch.isfinite(tensor).all()
    ]
    if bad:
        raise FloatingPointError(
            f"refusing to write the step-{step} checkpoint: non-finite values in {bad[:5]}"
            + (f" and {len(bad) - 5} more" if len(bad) > 5 else "")
        )


def save_checkpoint(
    directory: str | os.PathLike,
    *,
    model: nn.Module,
    trainer_state: Mapping[str, Any],
    config: Mapping[str, Any],
    step: int,
    variant: str,
) -> Path:
    """Write one checkpoint directory atomically (see the module docstring for its files).

    Args:
        directory: the final checkpoint directory (replaced if it exists).

    Keyword Args:
        model: the module whose state dict is the weights (the :class:`~dlam.objectives.DLAMLoss`,
            not a DDP wrapper).
        trainer_state: optimizer/scheduler/RNG/... state; tensors, numbers, strings, containers.
        config: JSON-serialisable run description (``config.json``).
        step: optimizer updates done.
        variant: the variant name (also stored in the safetensors metadata).

    Raises:
        FloatingPointError: the weights hold NaN/Inf (nothing is written).
    """
    final = Path(directory)
    _check_finite_weights(model, step)
    final.parent.mkdir(parents=True, exist_ok=True)
    tmp = final.with_name(f"{_TMP_PREFIX}{final.name}-{os.getpid()}")
    if tmp.exists():
        shutil.rmtree(tmp)
    tmp.mkdir()
    metadata = {"format": CHECKPOINT_FORMAT, "variant": variant, "step": str(step)}
    save_model(model, str(tmp / WEIGHTS_FILE), metadata=metadata)
    torch.save(
        {"format": CHECKPOINT_FORMAT, "version": CHECKPOINT_VERSION, "step": step, **trainer_state},
        tmp / STATE_FILE,
    )
    _json_dump(tmp / CONFIG_FILE, config)
    files = {}
    for name in (WEIGHTS_FILE, STATE_FILE, CONFIG_FILE):
        _fsync(tmp / name)
        files[name] = {"bytes": (tmp / name).stat().st_size, "sha256": _sha256(tmp / name)}
    manifest = {
        "format": CHECKPOINT_FORMAT,
        "version": CHECKPOINT_VERSION,
        "step": step,
        "variant": variant,
        "files": files,
    }
    _json_dump(tmp / MANIFEST_FILE, manifest)
    _fsync(tmp / MANIFEST_FILE)
    if final.exists():
        shutil.rmtree(final)
    os.replace(tmp, final)
    return final


# -- reading --------------------------------------------------------------------------------------


def resolve_checkpoint(path: str | os.PathLike) -> Path:
    """The checkpoint directory ``path`` names.

    ``path`` may be a checkpoint directory, a file inside one, a ``checkpoints`` directory (its
    ``latest`` pointer is followed) or a run's output directory.

    Raises:
        CheckpointError: nothing there is a dlam pretraining checkpoint.
    """
    path = Path(path)
    if path.is_file() and path.name != LATEST_FILE:
        path = path.parent
    if path.is_file():  # a ``latest`` pointer
        path = path.parent
    for root in (path, path / CHECKPOINTS_DIR):
        if (root / MANIFEST_FILE).is_file():
            return root
        pointer = root / LATEST_FILE
        if pointer.is_file():
            target = root / pointer.read_text().strip()
            if not target.is_dir():
                raise CheckpointError(
                    f"{pointer} points at {target.name!r}, which does not exist; the run's "
                    f"checkpoints are {sorted(p.name for p in root.glob(_PREFIX + '*'))}"
                )
            return target
    if not path.exists():
        raise CheckpointError(f"no checkpoint at {path}: the path does not exist")
    raise CheckpointError(
        f"{path} is not a dlam pretraining checkpoint: expected a directory with {MANIFEST_FILE}, "
        f"a '{LATEST_FILE}' pointer, or a run directory with {CHECKPOINTS_DIR}/{LATEST_FILE}"
    )


def _read_manifest(directory: Path) -> dict[str, Any]:
    manifest_path = directory / MANIFEST_FILE
    if not manifest_path.is_file():
        raise CheckpointError(
            f"{directory} is not a dlam pretraining checkpoint (no {MANIFEST_FILE}); it may be "
            "unfinished or written by another tool"
        )
    try:
        manifest = json.loads(manifest_path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as err:
        raise CheckpointError(f"{manifest_path} is corrupt (not JSON: {err})") from err
    if not isinstance(manifest, dict) or manifest.get("format") != CHECKPOINT_FORMAT:
        found = manifest.get("format") if isinstance(manifest, dict) else type(manifest).__name__
        raise CheckpointError(
            f"{directory} is not a dlam pretraining checkpoint: manifest format is {found!r}, "
            f"expected {CHECKPOINT_FORMAT!r}"
        )
    version = manifest.get("version")
    if version != CHECKPOINT_VERSION:
        raise CheckpointError(
            f"{directory} has checkpoint version {version!r}; this dlam reads version "
            f"{CHECKPOINT_VERSION}"
        )
    return manifest


def _verify(directory: Path, name: str, manifest: Mapping[str, Any]) -> Path:
    """Check one file against the manifest (size, then SHA-256)."""
    entry = manifest.get("files", {}).get(name)
    path = directory / name
    if entry is None:
        raise CheckpointError(f"{directory}/{MANIFEST_FILE} does not list {name}")
    if not path.is_file():
        raise CheckpointError(f"checkpoint {directory} is missing {name}")
    size = path.stat().st_size
    if size != entry["bytes"]:
        raise CheckpointError(
            f"{path} is truncated or was changed: {size} bytes, the manifest records "
            f"{entry['bytes']}"
        )
    if _sha256(path) != entry["sha256"]:
        raise CheckpointError(f"{path} is corrupt: its SHA-256 does not match the manifest")
    return path


def read_checkpoint_config(path: str | os.PathLike) -> tuple[Path, dict[str, Any]]:
    """``(checkpoint_dir, config.json contents)`` after checking the manifest and the file."""
    directory = resolve_checkpoint(path)
    manifest = _read_manifest(directory)
    config_path = _verify(directory, CONFIG_FILE, manifest)
    return directory, json.loads(config_path.read_text())


def weights_file_sha256(path: str | os.PathLike) -> str:
    """The sha256 (hex) of the ``model.safetensors`` of the checkpoint ``path`` names, as its
    manifest records it (what identifies the weights a comparison evaluated).

    Raises:
        CheckpointError: no dlam checkpoint there, or its manifest lists no weights file.
    """
    directory = resolve_checkpoint(path)
    entry = _read_manifest(directory).get("files", {}).get(WEIGHTS_FILE)
    if entry is None:
        raise CheckpointError(f"{directory}/{MANIFEST_FILE} does not list {WEIGHTS_FILE}")
    return str(entry["sha256"])


def load_weights(
    model: nn.Module, path: str | os.PathLike, *, device: torch.device | str = "cpu"
) -> int:
    """Load ``model.safetensors`` of a checkpoint into ``model`` (strict); returns the step.

    Raises:
        CheckpointError: the file fails the manifest check, is not dlam's, or its tensors do not
            fit ``model`` (missing/unexpected names or shapes are listed).
    """
    directory = resolve_checkpoint(path)
    manifest = _read_manifest(directory)
    weights = _verify(directory, WEIGHTS_FILE, manifest)
    try:
        with safe_open(str(weights), framework="pt") as f:
            metadata = f.metadata() or {}
    except (SafetensorError, OSError) as err:
        raise CheckpointError(f"{weights} is not a readable safetensors file: {err}") from err
    if metadata.get("format") != CHECKPOINT_FORMAT:
        raise CheckpointError(
            f"{weights} was not written by dlam pretraining (metadata format "
            f"{metadata.get('format')!r})"
        )
    try:
        load_model(model, str(weights), strict=True, device=str(device))
    except (RuntimeError, SafetensorError) as err:
        raise CheckpointError(
            f"the weights in {weights} (variant {metadata.get('variant')!r}) do not fit this "
            f"{type(model).__name__}: {err}"
        ) from err
    return int(manifest["step"])


def load_trainer_state(
    path: str | os.PathLike, *, map_location: torch.device | str = "cpu"
) -> dict[str, Any]:
    """``trainer.pt`` of a checkpoint, read with ``torch.load(weights_only=True)``."""
    directory = resolve_checkpoint(path)
    manifest = _read_manifest(directory)
    state_path = _verify(directory, STATE_FILE, manifest)
    try:
        state = torch.load(state_path, map_location=map_location, weights_only=True)
    except Exception as err:  # torch raises several types for unreadable pickles
        raise CheckpointError(f"{state_path} cannot be read safely: {err}") from err
    if not isinstance(state, dict) or state.get("format") != CHECKPOINT_FORMAT:
        raise CheckpointError(f"{state_path} is not a dlam pretraining trainer state")
    return state


# -- a run's checkpoint directory ------------------------------------------------------------------


class CheckpointManager:
    """The ``checkpoints/`` directory of one run: periodic ``step_*`` directories and ``latest``.

    Args:
        root: the ``checkpoints`` directory.

    Keyword Args:
        keep: keep at most this many ``step_*`` directories (oldest removed first; the latest is
            never removed). ``None`` keeps all.
    """

    def __init__(self, root: str | os.PathLike, *, keep: int | None = None) -> None:
        if keep is not None and keep < 1:
            raise ValueError(f"trainer.keep_checkpoints must be >= 1 or null, got {keep}")
        self.root = Path(root)
        self.keep = keep

    @staticmethod
    def name(step: int) -> str:
        return f"{_PREFIX}{step:08d}"

    def latest(self) -> Path | None:
        """The checkpoint ``latest`` points at, or ``None`` when the run has none yet."""
        if not (self.root / LATEST_FILE).is_file():
            return None
        return resolve_checkpoint(self.root)

    def checkpoints(self) -> list[Path]:
        """The finished ``step_*`` directories, oldest first."""
        if not self.root.is_dir():
            return []
        return sorted(p for p in self.root.glob(f"{_PREFIX}*") if (p / MANIFEST_FILE).is_file())

    def save(self, step: int, **kwargs: Any) -> Path:
        """:func:`save_checkpoint` into ``step_<step>``, then move ``latest`` and prune.

        Keyword Args:
            **kwargs: ``model``, ``trainer_state``, ``config``, ``variant`` of
                :func:`save_checkpoint`.
        """
        for stale in self.root.glob(f"{_TMP_PREFIX}*") if self.root.is_dir() else ():
            if stale.is_dir():
                shutil.rmtree(stale, ignore_errors=True)
        path = save_checkpoint(self.root / self.name(step), step=step, **kwargs)
        _write_text_atomic(self.root / LATEST_FILE, path.name + "\n")
        if self.keep is not None:
            for old in self.checkpoints()[: -self.keep]:
                if old != path:
                    shutil.rmtree(old, ignore_errors=True)
        return path
