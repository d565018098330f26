"""What the transition-model evaluations (``evaluate``, ``compare``) read, from their config: the
pretrained model of a checkpoint (or a randomly initialised one), the held-out windows, the
measurement settings, and a label per checkpoint."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import torch
from omegaconf import DictConfig, OmegaConf
from tensordict import TensorDict

from dlam.data.synthetic import DEFAULT_NOISE_LEVELS, UNCERTAIN_VIDEOS
from dlam.eval.informativeness import CollapseThresholds
from dlam.eval.model import EvalModel
from dlam.eval.suite import EvalSettings
from dlam.eval.windows import sprite_eval_windows
from dlam.modules import ModelConfig, build_model
from dlam.precision import Precision, resolve_precision
from dlam.variants import get_variant

__all__ = [
    "UNTRAINED_PREFIX",
    "default_name",
    "load_model",
    "load_windows",
    "settings_from_config",
    "unique_names",
]

#: ``checkpoint=untrained:<variant>`` builds a randomly initialised model (smoke runs only).
UNTRAINED_PREFIX = "untrained:"
#: Folder names inside a run directory that do not name the model.
_CHECKPOINT_DIR_NAMES = ("latest", "checkpoints")


def default_name(checkpoint: str) -> str:
    """A label for a checkpoint: its folder name, or ``<variant>-untrained``."""
    if checkpoint.startswith(UNTRAINED_PREFIX):
        return f"{checkpoint[len(UNTRAINED_PREFIX) :]}-untrained"
    path = Path(checkpoint)
    if path.suffix:
        path = path.parent
    while path.name in _CHECKPOINT_DIR_NAMES and path.parent != path:
        path = path.parent
    return path.name or str(checkpoint)


def load_model(
    checkpoint: str,
    cfg: DictConfig,
    *,
    name: str | None = None,
    precision: Precision | None = None,
) -> tuple[EvalModel, ModelConfig]:
    """The model of ``checkpoint`` and its size config.

    Args:
        checkpoint: a path for :func:`dlam.training.load_pretrained`, or ``untrained:<variant>``.
        cfg: the recipe config (``device``, ``precision``, ``untrained``).

    Keyword Args:
        name: label; defaults to :func:`default_name`.
        precision: of the network passes; defaults to ``cfg.precision`` resolved on
            ``cfg.device``.
    """
    name = name or default_name(checkpoint)
    device = torch.device(cfg.device)
    if precision is None:
        precision = resolve_precision(cfg.precision, device, announce=False)
    if checkpoint.startswith(UNTRAINED_PREFIX):
        variant = get_variant(checkpoint[len(UNTRAINED_PREFIX) :])
        model_config = ModelConfig.from_dict(OmegaConf.to_container(cfg.untrained.model))
        encoder, decoder = build_model(model_config, variant)
        model = EvalModel(
            encoder.to(device).eval(),
            decoder.to(device).eval(),
            variant,
            0.0,
            name,
            precision,
            {"checkpoint": checkpoint, "untrained": True},
        )
        return model, model_config
    try:
        from dlam.training import load_pretrained
    except ImportError as err:
        raise ImportError(
            f"loading {checkpoint!r} needs dlam.training.load_pretrained, which is not importable "
            f"({err}); use checkpoint=untrained:<variant> for a smoke run"
        ) from err
    pretrained = load_pretrained(checkpoint, device=device)
    model = EvalModel.from_pretrained(pretrained, name=name, precision=precision)
    model.info = {**(model.info or {}), "checkpoint": str(checkpoint)}
    return model, pretrained.model_config


def load_windows(
    cfg: DictConfig, *, image_size: int, num_segments: int
) -> tuple[TensorDict, dict[str, Any]]:
    """The held-out windows the config asks for, and their provenance.

    Args:
        cfg: the recipe config.

    Keyword Args:
        image_size: the model's frame side (synthetic windows are rendered at it; dataset frames
            must match it).
        num_segments: segments per window.

    Returns:
        ``(windows, data_info)``; see :func:`dlam.eval.evaluate` for the window layout.
    """
    synthetic = bool(cfg.synthetic) or cfg.data_path == "synthetic"
    info: dict[str, Any] = {"gap": int(cfg.gap), "seed": int(cfg.seed)}
    if synthetic:
        s = cfg.synthetic_data
        video = str(s.get("video", "sprites"))
        levels = _float_list(s.get("noise_levels"))
        windows = sprite_eval_windows(
            int(cfg.num_windows),
            gap=int(cfg.gap),
            num_segments=num_segments,
            image_size=image_size,
            sprite_size=int(s.sprite_size),
            num_episodes=int(s.num_episodes),
            num_distractors=int(s.num_distractors),
            seed=int(s.seed),
            video=video,
            noise_levels=levels,
        )
        info.update(source=f"synthetic {video}", video_seed=int(s.seed))
        if video in UNCERTAIN_VIDEOS:  # the levels the windows' true uncertainty comes from
            kind = UNCERTAIN_VIDEOS[video]
            info.update(noise=kind, noise_levels=levels or list(DEFAULT_NOISE_LEVELS[kind]))
        return windows, info
    if cfg.data_path is None:
        raise ValueError("set data_path=<dataset folder> or synthetic=true")
    import dlam.data as data

    missing = [f for f in ("load_dataset", "sample_eval_windows") if not hasattr(data, f)]
    if missing:
        raise ImportError(
            f"dlam.data does not provide {missing} yet; evaluate on synthetic=true meanwhile"
        )
    dataset = data.load_dataset(cfg.data_path)
    camera = cfg.camera
    if camera is None:
        if len(dataset.cameras) != 1:
            raise ValueError(f"the dataset has cameras {list(dataset.cameras)}; set camera=<name>")
        camera = dataset.cameras[0]
    windows = data.sample_eval_windows(
        dataset,
        gap=int(cfg.gap),
        num_segments=num_segments,
        num_windows=int(cfg.num_windows),
        camera=camera,
        seed=int(cfg.seed),
        split=cfg.split,
    )
    size = tuple(windows.get("pixels").shape[-2:])
    if size != (image_size, image_size):
        raise ValueError(
            f"dataset frames are {size[0]}x{size[1]}; the model expects {image_size}x{image_size}"
        )
    return windows, {
        **info,
        "source": str(cfg.data_path),
        "camera": camera,
        "split": cfg.split,
    }


def _float_list(values: Any) -> list[float] | None:
    return None if values is None else [float(v) for v in values]


def settings_from_config(cfg: DictConfig) -> EvalSettings:
    """:class:`~dlam.eval.EvalSettings` from the ``eval`` and ``thresholds`` groups."""
    return EvalSettings(
        **OmegaConf.to_container(cfg.eval),
        seed=int(cfg.seed),
        thresholds=CollapseThresholds(**OmegaConf.to_container(cfg.thresholds)),
    )


def unique_names(checkpoints: list[str], names: list[str] | None) -> list[str]:
    """One distinct label per checkpoint (given names, else folder names with ``-2``, ``-3``…)."""
    if names is not None:
        if len(names) != len(checkpoints):
            raise ValueError(f"{len(names)} names for {len(checkpoints)} checkpoints")
        if len(set(names)) != len(names):
            raise ValueError(f"names must be distinct, got {names}")
        return list(names)
    out: list[str] = []
    for checkpoint in checkpoints:
        base, name, i = default_name(checkpoint), default_name(checkpoint), 1
        while name in out:
            i += 1
            name = f"{base}-{i}"
        out.append(name)
    return out
