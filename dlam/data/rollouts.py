"""Turning a TorchRL env rollout into the arguments of :meth:`EpisodeDatasetWriter.add_episode`."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from tensordict import TensorDictBase

from dlam.keys import ACTION_KEY, IMAGE_KEY, INSTRUCTION_KEY, STATE_KEY, SUCCESS_KEY, image_key

__all__ = ["episode_from_rollout"]


def _instruction(rollout: TensorDictBase) -> str | None:
    value = rollout.get(INSTRUCTION_KEY, None)
    if value is None or isinstance(value, str):
        return value
    values = value.tolist() if hasattr(value, "tolist") else [value]
    while isinstance(values, list):
        values = values[0] if values else None
    return None if values is None else str(values)


def episode_from_rollout(rollout: TensorDictBase, cameras: Sequence[str]) -> dict[str, Any]:
    """Reads one episode out of a rollout ``[T]`` (as returned by ``EnvBase.rollout``).

    The stored frames are the root observations (frame ``t`` is the observation the action
    ``t`` was taken from); the final ``("next", ...)`` observation is not stored.

    Args:
        rollout (TensorDictBase): batch ``[T]`` with ``("observation", "image", <camera>)``
            uint8 ``[T, 3, H, W]``, ``action`` float ``[T, A]``, and optionally
            ``("observation", "state")`` float ``[T, S]``, ``("next", "success")`` bool
            ``[T, 1]`` and ``language_instruction`` (non-tensor).
        cameras (sequence of str): the cameras to read.

    Returns:
        Keyword arguments ``frames``, ``actions``, ``states``, ``success``, ``instruction`` of
        :meth:`~dlam.data.EpisodeDatasetWriter.add_episode`.
    """
    if rollout.batch_dims != 1:
        raise ValueError(
            f"A rollout must have one batch dimension [T], got batch size {list(rollout.shape)}."
        )
    available = list(rollout.get(IMAGE_KEY).keys()) if IMAGE_KEY in rollout.keys(True) else []
    missing = [c for c in cameras if image_key(c) not in rollout.keys(True)]
    if missing:
        raise KeyError(f"Rollout has no images for cameras {missing}; it has {available}.")
    success = rollout.get(("next", SUCCESS_KEY), None)
    return {
        "frames": {c: rollout.get(image_key(c)) for c in cameras},
        "actions": rollout.get(ACTION_KEY),
        "states": rollout.get(STATE_KEY, None),
        "success": None if success is None else bool(success.any()),
        "instruction": _instruction(rollout),
    }
