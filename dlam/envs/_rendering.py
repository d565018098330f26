"""Offscreen multi-camera rendering of a MuJoCo scene with one reused renderer.

One :class:`mujoco.Renderer` serves every camera (it switches cameras between frames): a
second renderer opened on the same model while the first is alive gave corrupted frames
with osmesa. Frames are rendered into preallocated buffers and returned as ``uint8
[3, H, W]`` tensors, the right way up.

A GL back end that cannot start (``MUJOCO_GL=osmesa`` without libOSMesa, ``MUJOCO_GL=egl``
without a working EGL driver) raises :class:`RenderingSetupError`, whose message says what to
install or set; :func:`rendering_setup_errors` translates these failures around any code that
builds a renderer (robosuite and LIBERO build their own).

:func:`mujoco_camera_pose` reads a camera's pose back from a model, for the render descriptions
the simulators' describe functions build (``metadata["render"]``, :mod:`dlam.data.format`).
"""

from __future__ import annotations

import contextlib
import os
import re
from collections.abc import Collection, Iterator, Sequence
from typing import Any

import numpy as np
import torch

__all__ = [
    "MujocoCameraRenderer",
    "RenderingSetupError",
    "mujoco_camera_pose",
    "rendering_setup_errors",
]


class RenderingSetupError(RuntimeError):
    """MuJoCo's offscreen GL back end (``MUJOCO_GL``) could not start.

    The message names the missing system library and the command that installs it; the
    original error is chained (``__cause__``).
    """


# what the GL back ends raise when their library is missing or cannot start
_GL_ERROR_TYPES = (ImportError, AttributeError, OSError, RuntimeError)
_GL_WORDS = re.compile(r"osmesa|\begl|opengl|\blibgl|gl ?context|pyopengl", re.IGNORECASE)


def _sudo() -> str:
    geteuid = getattr(os, "geteuid", None)
    return "" if geteuid is not None and geteuid() == 0 else "sudo "


def rendering_setup_message(error: BaseException) -> str | None:
    """The explanation of a GL back-end failure, or ``None`` if ``error`` is not one.

    A failure is one of PyOpenGL's errors (``OpenGL.error.NullFunctionError``: a GL function
    whose library is missing) or an import / attribute / OS / runtime error whose text names
    OSMesa, EGL or OpenGL. The explanation depends on ``MUJOCO_GL``.
    """
    if isinstance(error, RenderingSetupError):
        return None  # already explained
    from_pyopengl = type(error).__module__.split(".")[0] == "OpenGL"
    if not from_pyopengl and not (
        isinstance(error, _GL_ERROR_TYPES) and _GL_WORDS.search(str(error))
    ):
        return None
    backend = os.environ.get("MUJOCO_GL", "").strip().lower()
    install = f"{_sudo()}apt-get install -y libosmesa6"
    software = f"set MUJOCO_GL=osmesa PYOPENGL_PLATFORM=osmesa and install libosmesa6 (`{install}`)"
    if isinstance(error, ModuleNotFoundError) and (error.name or "").split(".")[0] == "OpenGL":
        fix = (
            "MuJoCo's offscreen back ends render through PyOpenGL, which is not installed: "
            f"`pip install PyOpenGL`; for software rendering also {software}."
        )
    elif backend == "osmesa":
        fix = (
            "MUJOCO_GL=osmesa renders through the OSMesa library (libOSMesa, Debian/Ubuntu "
            "package libosmesa6), which is missing or could not be loaded. Install it with "
            f"`{install}` (`make system-deps` does this) and keep MUJOCO_GL=osmesa "
            "PYOPENGL_PLATFORM=osmesa set."
        )
    elif backend == "egl":
        fix = (
            "MUJOCO_GL=egl needs a working EGL driver (libEGL with headless device support, "
            "normally a GPU driver), which is missing or could not start. Render in software "
            f"instead: {software}."
        )
    else:
        fix = (
            f"MUJOCO_GL={backend or '<unset>'} could not open a GL context. Render in software "
            f"instead: {software}."
        )
    kind = type(error)
    kind_name = (
        kind.__qualname__
        if kind.__module__ == "builtins"
        else f"{kind.__module__}.{kind.__qualname__}"
    )
    return (
        f"MuJoCo offscreen rendering could not start: {fix} (original error: {kind_name}: {error})"
    )


@contextlib.contextmanager
def rendering_setup_errors() -> Iterator[None]:
    """Raises :class:`RenderingSetupError` for a GL back-end failure inside the block.

    Other errors pass through unchanged.

    Examples:
        >>> with rendering_setup_errors():
        ...     renderer = mujoco.Renderer(model, 64, 64)
    """
    try:
        yield
    except Exception as error:
        message = rendering_setup_message(error)
        if message is None:
            raise
        raise RenderingSetupError(message) from error


# MUJOCO_GL=egl without an EGL library fails already when mujoco imports its GL back end
# (dlam.envs imports this module first, so that this is where mujoco is first imported)
with rendering_setup_errors():
    import mujoco


class MujocoCameraRenderer:
    """Renders named cameras of a MuJoCo model into ``uint8 [3, H, W]`` tensors.

    The renderer tunes the model for cheap software rendering when it is built (these are
    properties of the model, so they also hold for anything else rendering it afterwards):
    the shadow map is disabled (``vis.quality.shadowsize = 0``, ~6x cheaper with osmesa), the
    offscreen buffer is shrunk to the render size and, unless ``antialias`` is set,
    multisampling is off (``vis.quality.offsamples = 0``, ~2x cheaper).

    Args:
        model: the MuJoCo model.
        data: the MuJoCo data whose current state is rendered.
        cameras: camera names of the model, rendered in this order.

    Keyword Args:
        height: frame height in pixels. Defaults to ``64``.
        width: frame width in pixels. Defaults to ``height``.
        flipped: cameras whose raw frame is rotated by 180 degrees; both image axes of
            their frames are flipped. Defaults to none.
        antialias: keep 4x multisampling (slower). Defaults to ``False``.
        shadows: keep the model's shadow map (much slower). Defaults to ``False``.

    Raises:
        ValueError: if a camera is not in the model (the message lists the model's cameras)
            or a size is not positive.
        RenderingSetupError: if the GL back end of ``MUJOCO_GL`` cannot start (e.g.
            ``MUJOCO_GL=osmesa`` without libosmesa6).

    Examples:
        >>> renderer = MujocoCameraRenderer(model, data, ["corner2"], height=64)
        >>> frames = renderer.render()  # {"corner2": uint8 tensor [3, 64, 64]}
        >>> renderer.close()
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        cameras: Sequence[str],
        *,
        height: int = 64,
        width: int | None = None,
        flipped: Collection[str] = (),
        antialias: bool = False,
        shadows: bool = False,
    ) -> None:
        width = height if width is None else width
        if height <= 0 or width <= 0:
            raise ValueError(f"Render size must be positive, got height={height}, width={width}.")
        names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_CAMERA, i) for i in range(model.ncam)]
        unknown = [camera for camera in cameras if camera not in names]
        if unknown:
            raise ValueError(f"Camera(s) {unknown} not in the model; it has {names}.")
        self.cameras = tuple(cameras)
        self.height, self.width = int(height), int(width)
        self._camera_ids = [names.index(camera) for camera in self.cameras]
        self._flip = [camera in flipped for camera in self.cameras]
        self._data = data
        if not shadows:
            model.vis.quality.shadowsize = 0
        if not antialias:
            model.vis.quality.offsamples = 0
        model.vis.global_.offwidth = self.width
        model.vis.global_.offheight = self.height
        self._renderer: mujoco.Renderer | None = None
        with rendering_setup_errors():
            self._renderer = mujoco.Renderer(model, height=self.height, width=self.width)
        self._buffers = [np.empty((self.height, self.width, 3), np.uint8) for _ in self.cameras]

    def render_camera(self, index: int) -> torch.Tensor:
        """Renders camera number ``index`` of :attr:`cameras`.

        Returns:
            A fresh ``uint8 [3, H, W]`` tensor (safe to store; the buffer is reused).
        """
        if self._renderer is None:
            raise RuntimeError("This MujocoCameraRenderer is closed.")
        buffer = self._buffers[index]
        self._renderer.update_scene(self._data, camera=self._camera_ids[index])
        self._renderer.render(out=buffer)
        frame = torch.from_numpy(buffer).permute(2, 0, 1)
        # flip and contiguous both copy once, so the returned tensor never aliases the buffer
        return frame.flip((1, 2)) if self._flip[index] else frame.contiguous()

    def render(self) -> dict[str, torch.Tensor]:
        """Renders every camera.

        Returns:
            ``{camera: uint8 [3, H, W]}`` in the order of :attr:`cameras`.
        """
        return {camera: self.render_camera(i) for i, camera in enumerate(self.cameras)}

    def close(self) -> None:
        """Frees the GL context; further renders raise."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:  # never raise from a finaliser
            pass


# -- render descriptions: what a camera's frames depend on ------------------------------------


def mujoco_camera_pose(model: mujoco.MjModel, camera: str) -> dict[str, Any]:
    """The pose of ``camera`` as the model holds it now (after any override).

    Args:
        model: a raw :class:`mujoco.MjModel` (robosuite's wrapper: pass ``sim.model._model``).
        camera: the camera name.

    Returns:
        ``{"position": [x, y, z], "quaternion": [w, x, y, z], "fovy": float (degrees),
        "body": str}``: position and orientation relative to ``body`` (``"world"`` for a fixed
        camera), as ``model.cam_pos`` / ``cam_quat`` / ``cam_fovy`` hold them.

    Raises:
        ValueError: ``camera`` is not in the model (the message lists its cameras).
    """
    index = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera)
    if index < 0:
        names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_CAMERA, i) for i in range(model.ncam)]
        raise ValueError(f"Camera {camera!r} is not in the model; it has {names}.")
    body = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, int(model.cam_bodyid[index]))
    return {
        "position": [float(v) for v in model.cam_pos[index]],
        "quaternion": [float(v) for v in model.cam_quat[index]],
        "fovy": float(model.cam_fovy[index]),
        "body": body or "world",
    }
