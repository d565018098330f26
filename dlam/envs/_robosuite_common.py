"""Pieces shared by the robosuite-based envs (:mod:`dlam.envs.libero`, :mod:`dlam.envs.robosuite`).

Nothing here imports robosuite or LIBERO, so the module imports without the ``libero`` extra.

Render-speed switches (osmesa, two 128 px cameras, LIBERO scenes: ~210 ms -> ~120 ms a step):
robosuite renders every camera of an observation through one offscreen context,
``sim._render_context_offscreen``, whose ``MjvScene`` carries the shadow and reflection flags.
A hard reset (``hard_reset=True``) builds a new sim and context, so :func:`apply_render_flags`
must run after every reset.
"""

from __future__ import annotations

from typing import Any, Literal

import mujoco
import numpy as np
import torch
import torch.nn.functional as F

__all__ = [
    "Orientation",
    "apply_render_flags",
    "make_render_context_current",
    "proprio_state",
    "quat_to_axis_angle",
    "read_camera",
    "reset_gripper_actions",
]

#: How a raw robosuite frame (OpenGL convention: bottom row first) is turned the right way
#: up: ``"flip"`` reverses the rows (the true camera view); ``"rotate180"`` also mirrors
#: the columns (the LIBERO / openpi / OpenVLA convention, which their training data use).
Orientation = Literal["flip", "rotate180"]


def apply_render_flags(sim: Any, *, shadows: bool, reflections: bool) -> bool:
    """Sets the shadow and reflection flags of a robosuite sim's offscreen scene.

    Args:
        sim: a robosuite ``MjSim``.

    Keyword Args:
        shadows: render shadows (robosuite's default; slower).
        reflections: render reflections (robosuite's default; slower).

    Returns:
        ``True`` if a flag changed (frames rendered before look different), else ``False``
        (also when the sim has no offscreen context).
    """
    context = getattr(sim, "_render_context_offscreen", None)
    if context is None:
        return False
    changed = False
    for flag, value in (
        (mujoco.mjtRndFlag.mjRND_SHADOW, int(shadows)),
        (mujoco.mjtRndFlag.mjRND_REFLECTION, int(reflections)),
    ):
        changed |= int(context.scn.flags[flag]) != value
        context.scn.flags[flag] = value
    return changed


def make_render_context_current(sim: Any) -> None:
    """Makes a robosuite sim's offscreen GL context the current one before it renders.

    robosuite 1.4 makes a context current only when it is created, so with two envs in one
    process the older one rendered through the newer one's context (Lift next to Door:
    frames off by 0.4 grey levels on average). Call before every step and reset.
    """
    context = getattr(sim, "_render_context_offscreen", None)
    if context is not None:
        context.gl_ctx.make_current()


def reset_gripper_actions(robosuite_env: Any) -> None:
    """Zeroes the grippers' integrated actions, which robosuite 1.4 keeps across soft resets.

    A robosuite gripper integrates its commands into ``gripper.current_action``; a hard reset
    rebuilds the gripper (zeros), a soft reset (``hard_reset=False``) keeps the previous
    episode's value, so the same init state and actions gave a different episode (LIBERO
    spatial task 0, 10 dummy steps: sim state off by 2e-3). Call after every soft reset.
    """
    for robot in robosuite_env.robots:
        grippers = robot.gripper.values() if isinstance(robot.gripper, dict) else [robot.gripper]
        for gripper in grippers:
            if getattr(gripper, "current_action", None) is not None:
                gripper.current_action = np.zeros_like(gripper.current_action)


def quat_to_axis_angle(quat: np.ndarray) -> np.ndarray:
    """Axis-angle ``[3]`` (angle times unit axis) of an ``(x, y, z, w)`` quaternion ``[4]``."""
    quat = np.asarray(quat, dtype=np.float64)
    w = float(np.clip(quat[3], -1.0, 1.0))
    sin_half = np.sqrt(max(1.0 - w * w, 0.0))
    if sin_half < 1e-8:
        return np.zeros(3, dtype=np.float64)
    return quat[:3] * (2.0 * np.arccos(w) / sin_half)


def proprio_state(obs: dict[str, np.ndarray], robot: str = "robot0") -> torch.Tensor:
    """The 8-dim proprioceptive state of the openpi / LeRobot LIBERO convention.

    Args:
        obs: a robosuite observation dict.
        robot: the robot prefix. Defaults to ``"robot0"``.

    Returns:
        ``float32 [8]``: end-effector position ``[3]``, end-effector orientation as axis-angle
        ``[3]``, gripper finger positions ``[2]``.
    """
    parts = (
        obs[f"{robot}_eef_pos"],
        quat_to_axis_angle(obs[f"{robot}_eef_quat"]),
        obs[f"{robot}_gripper_qpos"],
    )
    return torch.from_numpy(np.concatenate(parts).astype(np.float32))


def read_camera(
    frame: np.ndarray, *, orientation: Orientation, resolution: int | None = None
) -> torch.Tensor:
    """Turns a raw robosuite camera frame into a ``uint8 [3, H, W]`` tensor.

    Args:
        frame: ``uint8 [h, w, 3]`` as robosuite returns it (OpenGL convention, upside down).

    Keyword Args:
        orientation: ``"flip"`` or ``"rotate180"`` (see :data:`Orientation`).
        resolution: square output size; a frame of another size is resized (bilinear with
            antialiasing). ``None`` keeps the rendered size.

    Returns:
        A fresh ``uint8 [3, H, W]`` tensor.
    """
    frame = frame[::-1, ::-1] if orientation == "rotate180" else frame[::-1]
    image = torch.from_numpy(np.ascontiguousarray(frame)).permute(2, 0, 1).contiguous()
    if resolution is None or image.shape[-2:] == (resolution, resolution):
        return image
    resized = F.interpolate(
        image[None].float(),
        size=(resolution, resolution),
        mode="bilinear",
        antialias=True,
        align_corners=False,
    )
    return resized[0].round_().clamp_(0, 255).to(torch.uint8)
