"""MetaWorld (3.x, v3 tasks) as a TorchRL env: rendered cameras, state, instruction, success.

:func:`make_metaworld_env` builds one MT1 task env the way ``gymnasium.make("Meta-World/MT1",
env_name=..., seed=S)`` does (through :func:`metaworld.make_mt_envs`, the function that entry
point calls), wraps it in :class:`MetaWorldWrapper` (a :class:`~torchrl.envs.GymWrapper`) and
adds the :class:`~dlam.envs.transforms.LanguageInstruction` and
:class:`~dlam.envs.transforms.RenderCameras` transforms.

Seeding (checked with metaworld 3.1.1): object and goal positions follow the seed given at
construction, not ``reset(seed=...)`` (which MetaWorld ignores). The seed fixes the 50 MT1
task variants (object / goal placements) and the generator that draws one variant per
episode, so episode ``e`` of an env seeded with ``S`` is the same in every run.
``env.set_seed(S)`` re-seeds both and restarts the episode counter, which makes the env
equivalent to a fresh one built with ``seed=S`` (so TorchRL's ``ParallelEnv`` / collector
seeding does the right thing).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import gymnasium
import metaworld
import numpy as np
import torch
from metaworld.wrappers import RandomTaskSelectWrapper
from tensordict import TensorDictBase
from torchrl.data import Categorical, Composite, Unbounded
from torchrl.envs import Compose, GymWrapper, TransformedEnv
from torchrl.envs.gym_like import BaseInfoDictReader

from dlam.configs import load_yaml
from dlam.envs._rendering import mujoco_camera_pose
from dlam.envs.instructions import metaworld_instruction
from dlam.envs.metaworld_tasks import (
    FLIPPED_CAMERAS,
    TASK_SUFFIX,
    canonical_task,
    validate_cameras,
)
from dlam.envs.transforms import LanguageInstruction, RenderCameras
from dlam.keys import EPISODE_KEY, FULL_STATE_KEY, STATE_KEY, SUCCESS_KEY
from dlam.registry import Registry

__all__ = [
    "FULL_STATE_KEY",
    "METAWORLD_PRESETS",
    "METAWORLD_RENDER_ARGS",
    "MetaWorldWrapper",
    "describe_metaworld_render",
    "make_metaworld_env",
    "make_metaworld_env_from_preset",
    "metaworld_render_settings",
]

#: Number of leading observation dims that form the proprioceptive state (hand xyz, gripper).
STATE_DIM = 4

#: The hydra config of each protocol preset under ``dlam/configs/env/``, in table order.
_PRESET_CONFIGS: dict[str, str] = {
    "default": "metaworld",  # data collection: two views, 64 px
    "alam": "metaworld_alam",  # ALAM release (the DLAM paper's comparison), corner2 moved
    "lerobot": "metaworld_lerobot",  # LeRobot: corner2, 400 steps, stop on success
}
#: Protocol presets (keyword arguments of :func:`make_metaworld_env`), read from their hydra
#: configs ``dlam/configs/env/metaworld*.yaml``, the one place they are written, less
#: ``_target_`` and the per-call ``task``. The files' comments give each protocol.
METAWORLD_PRESETS: Registry[dict[str, Any]] = Registry(
    "MetaWorld preset",
    {
        name: load_yaml("env", file, drop=("_target_", "task"))
        for name, file in _PRESET_CONFIGS.items()
    },
)

#: The :func:`make_metaworld_env` arguments of a preset that change pixels without being the
#: dataset's choice of cameras and resolution: what ``collect data.env_preset=<name>`` applies.
METAWORLD_RENDER_ARGS: tuple[str, ...] = ("camera_positions", "antialias")


def metaworld_render_settings(preset: str) -> dict[str, Any]:
    """The render arguments (:data:`METAWORLD_RENDER_ARGS`) preset ``preset`` sets.

    Raises:
        ValueError: on an unknown preset (the message lists the valid ones).
    """
    settings = METAWORLD_PRESETS[preset]
    return {key: settings[key] for key in METAWORLD_RENDER_ARGS if key in settings}


class _SuccessReader(BaseInfoDictReader):
    """Writes ``success`` (``bool [*B, 1]``) from MetaWorld's ``info["success"]``.

    Reset infos carry no success flag; they read as ``False``.
    """

    def __init__(self, key: str = SUCCESS_KEY) -> None:
        self.key = key

    def __call__(self, info_dict: dict[str, Any], tensordict: TensorDictBase) -> TensorDictBase:
        success = bool(info_dict.get("success", 0.0))
        tensordict.set(self.key, torch.tensor([success], device=tensordict.device))
        return tensordict

    @property
    def info_spec(self) -> Composite:
        return Composite({self.key: Categorical(2, shape=(1,), dtype=torch.bool)}, shape=[])


class MetaWorldWrapper(GymWrapper):
    """:class:`~torchrl.envs.GymWrapper` of one MetaWorld MT1 env (``metaworld.make_mt_envs``).

    Keys written at reset and at every step (unbatched env)::

        ("observation", "full_state")   float32 [39]   the full MetaWorld observation
        ("observation", "state")        float32 [4]    hand xyz + gripper opening
        success                         bool    [1]    info["success"] (False at reset)
        episode                         int64   []     episodes reset so far minus one

    plus ``reward`` ``float32 [1]`` and ``done`` / ``terminated`` / ``truncated``
    ``bool [1]`` at every step. The simulator is exposed as :attr:`mujoco_model` and
    :attr:`mujoco_data` for :class:`~dlam.envs.transforms.RenderCameras`.

    Args:
        env: a MetaWorld env built by :func:`metaworld.make_mt_envs` for one task (it must
            contain a :class:`metaworld.wrappers.RandomTaskSelectWrapper`).

    Keyword Args:
        **kwargs: forwarded to :class:`~torchrl.envs.GymWrapper` (e.g. ``device``).

    Raises:
        TypeError: if ``env`` has no MetaWorld task selector.
    """

    def __init__(self, env: gymnasium.Env, **kwargs: Any) -> None:
        super().__init__(env=env, **kwargs)
        self._task_selector = self._find_task_selector(env)
        self._episode = -1
        self.set_info_dict_reader(_SuccessReader())

    @staticmethod
    def _find_task_selector(env: gymnasium.Env) -> RandomTaskSelectWrapper:
        layer = env
        while not isinstance(layer, RandomTaskSelectWrapper):
            if not isinstance(layer, gymnasium.Wrapper):
                raise TypeError(
                    "MetaWorldWrapper needs an env from metaworld.make_mt_envs(<task>) (with a "
                    f"RandomTaskSelectWrapper); got {env}."
                )
            layer = layer.env
        return layer

    @property
    def task_name(self) -> str:
        """The MetaWorld env id (``"reach-v3"``)."""
        return self._task_selector.tasks[0].env_name

    @property
    def mujoco_model(self):
        """The simulator's ``mujoco.MjModel``."""
        return self._env.unwrapped.model

    @property
    def mujoco_data(self):
        """The simulator's ``mujoco.MjData``."""
        return self._env.unwrapped.data

    def _make_specs(self, env: gymnasium.Env, batch_size: torch.Size | None = None) -> None:
        super()._make_specs(env, batch_size=batch_size)
        obs_dim = env.observation_space.shape[-1]
        self.observation_spec = Composite(
            observation=Composite(
                full_state=Unbounded(shape=(obs_dim,), dtype=torch.float32, device=self.device),
                state=Unbounded(shape=(STATE_DIM,), dtype=torch.float32, device=self.device),
                shape=(),
            ),
            **{EPISODE_KEY: Unbounded(shape=(), dtype=torch.int64, device=self.device)},
            shape=(),
        )

    def read_obs(self, observations: np.ndarray) -> dict[str, Any]:
        full_state = torch.as_tensor(observations, dtype=torch.float32)
        return {
            FULL_STATE_KEY[0]: {
                FULL_STATE_KEY[1]: full_state,
                STATE_KEY[1]: full_state[:STATE_DIM].clone(),
            },
            EPISODE_KEY: torch.tensor(self._episode),
        }

    def _reset(self, tensordict: TensorDictBase | None = None, **kwargs: Any) -> TensorDictBase:
        self._episode += 1
        return super()._reset(tensordict, **kwargs)

    def _set_seed(self, seed: int | None) -> None:
        if seed is None:
            return
        seed = int(seed)
        # the same two seeded pieces make_mt_envs(seed=seed) builds: the 50 task variants
        # and the generator that draws one per episode
        self._task_selector.tasks = metaworld.MT1(self.task_name, seed=seed).train_tasks
        self._env.unwrapped.seed(seed)
        self._episode = -1


def make_metaworld_env(
    task: str,
    *,
    cameras: str | Sequence[str] = ("corner2", "gripperPOV"),
    resolution: int = 64,
    max_episode_steps: int = 200,
    seed: int | None = 0,
    terminate_on_success: bool = False,
    device: str | torch.device = "cpu",
    render: bool = True,
    camera_positions: Mapping[str, Sequence[float]] | None = None,
    antialias: bool = False,
) -> TransformedEnv:
    """Builds a MetaWorld MT50 task as a TorchRL env.

    Keys written at reset and at every step (unbatched env; ``H = W = resolution``)::

        ("observation", "image", <camera>)   uint8   [3, H, W]   one per camera (if render)
        ("observation", "state")             float32 [4]         hand xyz + gripper opening
        ("observation", "full_state")        float32 [39]        full MetaWorld observation
        language_instruction                 str                 the task's instruction
        success                              bool    [1]         info["success"]
        episode                              int64   []          0 for the first episode

    ``action`` is ``float32 [4]`` in ``[-1, 1]`` (hand xyz delta, gripper effort). Episodes
    are truncated after ``max_episode_steps`` steps and, if ``terminate_on_success``,
    terminated at the first successful step. Corner cameras are flipped on both image axes
    so that every frame is the right way up.

    Args:
        task: an MT50 task name, with or without ``-v3`` (see
            :data:`~dlam.envs.metaworld_tasks.MT50_TASKS`).

    Keyword Args:
        cameras: camera name(s) to render, from
            :data:`~dlam.envs.metaworld_tasks.METAWORLD_CAMERAS`. Defaults to
            ``("corner2", "gripperPOV")``.
        resolution: square frame size in pixels. Defaults to ``64``.
        max_episode_steps: episode length limit. Defaults to ``200``.
        seed: seed of the object / goal placements of every episode (see the module
            docstring); ``None`` leaves them unseeded. Defaults to ``0``.
        terminate_on_success: end an episode at its first successful step. Defaults to
            ``False``.
        device: device of the output tensordicts. Defaults to ``"cpu"``.
        render: render the cameras; ``False`` gives a state-only env (no image keys).
            Defaults to ``True``.
        camera_positions: ``{camera: [x, y, z]}`` overriding camera positions in the model
            (e.g. the ALAM preset's corner2). Defaults to none.
        antialias: render with 4x multisampling (about 2x slower). Defaults to ``False``.

    Returns:
        A :class:`~torchrl.envs.TransformedEnv` around a :class:`MetaWorldWrapper`.

    Raises:
        ValueError: on an unknown task or camera name (the message lists the valid ones) or
            a non-positive ``resolution`` / ``max_episode_steps``; raised before any
            simulator is built.

    Examples:
        >>> env = make_metaworld_env("reach", cameras=["corner2"], resolution=64)
        >>> td = env.rollout(3)
        >>> td["next", "observation", "image", "corner2"].shape
        torch.Size([3, 3, 64, 64])
    """
    name = canonical_task(task)
    cameras = validate_cameras(cameras) if render else ()
    moved = validate_cameras(list(camera_positions)) if camera_positions else ()
    if resolution <= 0:
        raise ValueError(f"resolution must be positive, got {resolution}.")
    if max_episode_steps <= 0:
        raise ValueError(f"max_episode_steps must be positive, got {max_episode_steps}.")
    for camera in moved:
        if len(camera_positions[camera]) != 3:
            raise ValueError(
                f"camera_positions[{camera!r}] must be [x, y, z], got {camera_positions[camera]}."
            )

    gym_env = metaworld.make_mt_envs(
        name + TASK_SUFFIX,
        seed=seed,
        max_episode_steps=max_episode_steps,
        terminate_on_success=terminate_on_success,
    )
    # MetaWorld raises past its own path limit (500 steps); align it with the time limit
    gym_env.unwrapped.max_path_length = max_episode_steps
    model = gym_env.unwrapped.model
    for camera in moved:
        model.cam_pos[model.camera(camera).id] = camera_positions[camera]

    transforms = [LanguageInstruction(metaworld_instruction(name))]
    if render:
        transforms.append(
            RenderCameras(
                cameras,
                resolution=resolution,
                flipped=FLIPPED_CAMERAS.intersection(cameras),
                antialias=antialias,
            )
        )
    return TransformedEnv(MetaWorldWrapper(gym_env, device=device), Compose(*transforms))


def make_metaworld_env_from_preset(preset: str, task: str, **overrides: Any) -> TransformedEnv:
    """Builds :func:`make_metaworld_env` with a protocol preset of :data:`METAWORLD_PRESETS`.

    Args:
        preset: ``"default"``, ``"alam"`` or ``"lerobot"``.
        task: the MT50 task.

    Keyword Args:
        **overrides: keyword arguments of :func:`make_metaworld_env` that replace the preset's.

    Raises:
        ValueError: on an unknown preset (the message lists the valid ones).
    """
    return make_metaworld_env(task, **{**METAWORLD_PRESETS[preset], **overrides})


def describe_metaworld_render(env: TransformedEnv, *, preset: str | None = None) -> dict[str, Any]:
    """What the frames of a built MetaWorld env depend on (its render description).

    The camera poses are read back from the env's MuJoCo model (after any
    ``camera_positions`` override); flips, resolution and switches from its
    :class:`~dlam.envs.transforms.RenderCameras`. Collection writes this as
    ``metadata["render"]``; evaluation describes its env with the same function and compares.

    Args:
        env: an env of :func:`make_metaworld_env` (rendering).

    Keyword Args:
        preset: the :data:`METAWORLD_PRESETS` name the env was built with, recorded as a name
            (not compared). Defaults to ``None``.

    Returns:
        ``{"simulator": "metaworld", "preset": str | None, "cameras": {<camera>: {"position":
        [3], "quaternion": [4] (w, x, y, z), "fovy": float, "body": str, "flipped": bool,
        "resolution": [H, W]}}, "settings": {"shadows": bool, "antialias": bool}}``.

    Raises:
        ValueError: ``env`` renders no camera (built with ``render=False``).
    """
    transforms = list(env.transform) if isinstance(env.transform, Compose) else [env.transform]
    render = next((t for t in transforms if isinstance(t, RenderCameras)), None)
    if render is None:
        raise ValueError(
            "describe_metaworld_render needs an env that renders cameras (a RenderCameras "
            f"transform); got transforms {[type(t).__name__ for t in transforms]}."
        )
    model = env.base_env.mujoco_model
    return {
        "simulator": "metaworld",
        "preset": preset,
        "cameras": {
            camera: {
                **mujoco_camera_pose(model, camera),
                "flipped": camera in render.flipped,
                "resolution": [render.resolution, render.resolution],
            }
            for camera in render.cameras
        },
        "settings": {"shadows": bool(render.shadows), "antialias": bool(render.antialias)},
    }
