"""TorchRL loggers for the pretraining recipe (CSV by default; TensorBoard and W&B on request).

Metrics are slash-namespaced (``train/loss_rec``, ``perf/steps_per_s``). The CSV logger writes
``<log_dir>/<exp_name>/scalars/<namespace>/<name>.csv`` with one ``step,value`` row per log step.
Images (:func:`log_image`) go to TensorBoard and W&B as images; the CSV logger has none, its
callers write PNG files under :func:`csv_image_dir` instead.
"""

from __future__ import annotations

import csv
import importlib.util
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import torch
from torchrl.record.loggers import Logger

__all__ = [
    "LOGGER_BACKENDS",
    "csv_image_dir",
    "log_image",
    "logger_resume_state",
    "make_logger",
    "read_csv_scalars",
    "truncate_csv_scalars",
]

#: Accepted values of ``logger.backend`` (``none`` disables logging).
LOGGER_BACKENDS = ("csv", "tensorboard", "wandb", "none")

_INSTALL_HINTS = {"tensorboard": "pip install tensorboard", "wandb": "pip install wandb"}


def _require(package: str, backend: str) -> None:
    if importlib.util.find_spec(package) is None:
        raise ImportError(
            f"logger.backend={backend!r} needs the {package!r} package, which is not installed: "
            f"{_INSTALL_HINTS[package]} (or use logger=csv)"
        )


def make_logger(
    backend: str | None,
    *,
    log_dir: str | Path,
    exp_name: str = "logs",
    project: str | None = None,
    entity: str | None = None,
    mode: str | None = None,
    resume_state: Mapping[str, Any] | None = None,
    config: Mapping[str, Any] | None = None,
) -> Logger | None:
    """A TorchRL logger, or ``None`` for ``backend`` ``"none"``/``None``.

    Args:
        backend: one of :data:`LOGGER_BACKENDS`.

    Keyword Args:
        log_dir: directory of the logs (the run's output directory).
        exp_name: experiment name (the CSV/TensorBoard sub-directory, the W&B run name).
        project, entity, mode: W&B project, entity and mode (``"online"``, ``"offline"``).
        resume_state: :func:`logger_resume_state` of the interrupted run (continues its W&B run).
        config: the resolved run config, logged as hyper-parameters (W&B and TensorBoard).

    Raises:
        ValueError: unknown backend. ImportError: the backend's package is missing (with the
        pip command to install it).
    """
    if backend in (None, "none"):
        return None
    if backend not in LOGGER_BACKENDS:
        raise ValueError(f"logger.backend={backend!r}; expected one of {list(LOGGER_BACKENDS)}")
    log_dir = str(log_dir)
    if backend == "csv":
        from torchrl.record.loggers.csv import CSVLogger

        return CSVLogger(exp_name=exp_name, log_dir=log_dir)
    if backend == "tensorboard":
        _require("tensorboard", backend)
        from torchrl.record.loggers.tensorboard import TensorboardLogger

        logger = TensorboardLogger(exp_name=exp_name, log_dir=log_dir)
    else:
        _require("wandb", backend)
        from torchrl.record.loggers.wandb import WandbLogger

        run_id = (resume_state or {}).get("wandb_id")
        kwargs: dict[str, Any] = {"project": project, "id": run_id}
        if entity is not None:
            kwargs["entity"] = entity
        if mode is not None:
            kwargs["mode"] = mode
        logger = WandbLogger(exp_name=exp_name, save_dir=log_dir, **kwargs)
    if config is not None:
        logger.log_hparams(dict(config))
    return logger


def logger_resume_state(logger: Logger | None) -> dict[str, Any]:
    """What a resumed run needs to continue ``logger``'s stream (the W&B run id), JSON-safe."""
    if logger is None or type(logger).__name__ != "WandbLogger":
        return {}
    return {"wandb_id": getattr(logger.experiment, "id", None)}


def _scalar_files(log_dir: str | Path, exp_name: str) -> list[Path]:
    root = Path(log_dir) / exp_name / "scalars"
    return sorted(root.rglob("*.csv")) if root.is_dir() else []


def truncate_csv_scalars(log_dir: str | Path, exp_name: str, step: int) -> None:
    """Drop the CSV rows logged after ``step`` (a killed run logs past its last checkpoint).

    Resuming from the checkpoint of ``step`` then re-logs those steps, so each file holds one row
    per log step, as an uninterrupted run would.
    """
    for path in _scalar_files(log_dir, exp_name):
        with path.open() as f:
            rows = [row for row in csv.reader(f) if row and int(row[0]) <= step]
        tmp = path.with_suffix(".csv.tmp")
        with tmp.open("w", newline="") as f:
            csv.writer(f, lineterminator="\n").writerows(rows)
        tmp.replace(path)


def read_csv_scalars(log_dir: str | Path, exp_name: str = "logs") -> dict[str, dict[int, float]]:
    """``{"train/loss_rec": {step: value}}`` from a CSV log (later rows win on repeated steps)."""
    root = Path(log_dir) / exp_name / "scalars"
    out: dict[str, dict[int, float]] = {}
    for path in _scalar_files(log_dir, exp_name):
        name = path.relative_to(root).with_suffix("").as_posix()
        with path.open() as f:
            out[name] = {int(step): float(value) for step, value in csv.reader(f)}
    return out


def csv_image_dir(logger: Logger | None) -> Path | None:
    """``<log_dir>/<exp_name>/images`` of a CSV logger (next to its ``scalars/``), else ``None``."""
    if logger is None or type(logger).__name__ != "CSVLogger":
        return None
    return Path(logger.experiment.log_dir) / "images"


def log_image(logger: Logger | None, name: str, image: torch.Tensor, step: int) -> bool:
    """Log one image where the backend has images (TensorBoard, W&B).

    TorchRL's loggers have no image call: TensorBoard gets ``add_image`` on its writer, W&B a
    ``wandb.Image`` through :meth:`~torchrl.record.loggers.Logger.log_metrics` (its step
    bookkeeping is the scalars').

    Args:
        logger: the run's logger (``None``: nothing is logged).
        name: slash-namespaced tag (``watch/reconstruction``).
        image: float ``[H, W, C]`` in [0, 1].
        step: the training step.

    Returns:
        Whether the backend took the image (``False`` for CSV and ``None``: write a PNG instead,
        see :func:`csv_image_dir`).
    """
    kind = type(logger).__name__
    if kind == "TensorboardLogger":
        logger.experiment.add_image(name, image.clamp(0, 1), global_step=step, dataformats="HWC")
        return True
    if kind == "WandbLogger":
        import wandb

        pixels = (image.clamp(0, 1) * 255).round().to(torch.uint8).cpu().numpy()
        logger.log_metrics({name: wandb.Image(pixels)}, step=step)
        return True
    return False
