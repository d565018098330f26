"""Offscreen multi-camera rendering of a MuJoCo scene with one reused renderer.

One :class:`mujoco.Renderer` serves every camera (it switches cameras between frames): a
second renderer opened on the same model while the first is alive gave corrupted frames
with osmesa. Frames are rendered into preallocated buffers and returned as ``uint8
[3, H, W]`` tensors, the right way up.
"""

from __future__ import annotations

from collections.abc import Collection, Sequence

import mujoco
import numpy as np
import torch

__all__ = ["MujocoCameraRenderer"]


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
        self._renderer: mujoco.Renderer | None = mujoco.Renderer(
            model, height=self.height, width=self.width
        )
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
