"""Observation transforms of dlam envs: camera rendering and the language instruction.

Both transforms only add entries, at reset and at every step; their spec hooks declare the
new keys.
"""

from __future__ import annotations

from collections.abc import Collection, Sequence

import torch
from tensordict import TensorDictBase
from tensordict.utils import NestedKey
from torchrl.data import Bounded, Composite, NonTensor
from torchrl.envs import EnvBase, Transform

from dlam.envs._rendering import MujocoCameraRenderer
from dlam.keys import INSTRUCTION_KEY, image_key

__all__ = ["LanguageInstruction", "RenderCameras"]


class RenderCameras(Transform):
    """Renders MuJoCo cameras of the base env at reset and after every step.

    The base env must expose its simulator as ``mujoco_model`` and ``mujoco_data``
    attributes (as :class:`~dlam.envs.metaworld.MetaWorldWrapper` does). One
    :class:`~dlam.envs._rendering.MujocoCameraRenderer` is built lazily on first use, inside
    the process that steps the env (so :class:`~torchrl.envs.ParallelEnv` workers each own
    theirs), and serves all cameras.

    Keys written (``H = W = resolution``)::

        ("observation", "image", <camera>)   uint8 [*B, 3, H, W]   (or the given out_keys)

    Args:
        cameras: camera names of the model, in rendering order.

    Keyword Args:
        resolution: frame height and width in pixels. Defaults to ``64``.
        flipped: cameras whose raw frame is rotated by 180 degrees (both image axes are
            flipped). Defaults to none.
        antialias: keep 4x multisampling (about 2x slower with osmesa). Defaults to ``False``.
        shadows: keep the model's shadow map (about 6x slower). Defaults to ``False``.
        out_keys: one output key per camera. Defaults to ``image_key(camera)``.

    Raises:
        ValueError: on an empty or duplicated camera list, a non-positive resolution or an
            ``out_keys`` list of the wrong length.

    Examples:
        >>> env = TransformedEnv(MetaWorldWrapper(gym_env), RenderCameras(["corner2"]))
        >>> env.reset()["observation", "image", "corner2"].shape
        torch.Size([3, 64, 64])
    """

    def __init__(
        self,
        cameras: Sequence[str],
        *,
        resolution: int = 64,
        flipped: Collection[str] = (),
        antialias: bool = False,
        shadows: bool = False,
        out_keys: Sequence[NestedKey] | None = None,
    ) -> None:
        cameras = tuple(cameras)
        if not cameras or len(set(cameras)) != len(cameras):
            raise ValueError(f"cameras must be a non-empty list of distinct names, got {cameras}.")
        if resolution <= 0:
            raise ValueError(f"resolution must be positive, got {resolution}.")
        if out_keys is None:
            out_keys = [image_key(camera) for camera in cameras]
        elif len(out_keys) != len(cameras):
            raise ValueError(
                f"Got {len(out_keys)} out_keys for {len(cameras)} cameras {cameras}; "
                "pass one key per camera."
            )
        super().__init__(in_keys=[], out_keys=list(out_keys))
        self.cameras = cameras
        self.resolution = int(resolution)
        self.flipped = frozenset(flipped)
        self.antialias = antialias
        self.shadows = shadows
        self._renderer: MujocoCameraRenderer | None = None

    @property
    def renderer(self) -> MujocoCameraRenderer | None:
        """The renderer, once the first reset or step has built it (else ``None``)."""
        return self._renderer

    def _build_renderer(self) -> MujocoCameraRenderer:
        parent = self.parent
        base_env: EnvBase | None = None if parent is None else parent.base_env
        model = getattr(base_env, "mujoco_model", None)
        data = getattr(base_env, "mujoco_data", None)
        if model is None or data is None:
            raise RuntimeError(
                "RenderCameras must sit in a TransformedEnv whose base env exposes "
                f"`mujoco_model` and `mujoco_data`; got base env {type(base_env).__name__}."
            )
        return MujocoCameraRenderer(
            model,
            data,
            self.cameras,
            height=self.resolution,
            flipped=self.flipped,
            antialias=self.antialias,
            shadows=self.shadows,
        )

    def _call(self, next_tensordict: TensorDictBase) -> TensorDictBase:
        if self._renderer is None:
            self._renderer = self._build_renderer()
        for index, key in enumerate(self.out_keys):
            next_tensordict.set(key, self._renderer.render_camera(index))
        return next_tensordict

    def _reset(
        self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase
    ) -> TensorDictBase:
        return self._call(tensordict_reset)

    def transform_observation_spec(self, observation_spec: Composite) -> Composite:
        shape = (*observation_spec.shape, 3, self.resolution, self.resolution)
        for key in self.out_keys:
            observation_spec[key] = Bounded(
                low=0, high=255, shape=shape, dtype=torch.uint8, device=observation_spec.device
            )
        return observation_spec

    def close(self) -> None:
        """Frees the renderer's GL context (a later step builds a new one)."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def clone(self) -> RenderCameras:
        copy = super().clone()
        copy._renderer = None  # a renderer belongs to one env's model
        return copy

    def __getstate__(self) -> dict:
        state = dict(super().__getstate__())
        state["_renderer"] = None
        return state

    def __repr__(self) -> str:
        return (
            f"{type(self).__name__}(cameras={list(self.cameras)}, resolution={self.resolution}, "
            f"flipped={sorted(self.flipped)})"
        )


class LanguageInstruction(Transform):
    """Writes a constant natural-language instruction at reset and after every step.

    Keys written::

        language_instruction   str (NonTensorData; NonTensorStack when batched)

    Args:
        instruction: the instruction text.

    Keyword Args:
        out_key: where to write it. Defaults to :data:`dlam.keys.INSTRUCTION_KEY`.

    Raises:
        ValueError: if the instruction is empty or not a string.
    """

    def __init__(self, instruction: str, *, out_key: NestedKey = INSTRUCTION_KEY) -> None:
        if not isinstance(instruction, str) or not instruction:
            raise ValueError(f"instruction must be a non-empty string, got {instruction!r}.")
        super().__init__(in_keys=[], out_keys=[out_key])
        self.instruction = instruction

    def _call(self, next_tensordict: TensorDictBase) -> TensorDictBase:
        next_tensordict.set_non_tensor(self.out_keys[0], self.instruction)
        return next_tensordict

    def _reset(
        self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase
    ) -> TensorDictBase:
        return self._call(tensordict_reset)

    def transform_observation_spec(self, observation_spec: Composite) -> Composite:
        observation_spec[self.out_keys[0]] = NonTensor(
            shape=observation_spec.shape,
            example_data=self.instruction,
            device=observation_spec.device,
        )
        return observation_spec

    def __repr__(self) -> str:
        return f"{type(self).__name__}(instruction={self.instruction!r})"
