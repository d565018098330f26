"""robosuite's own tasks (Lift, Stack, PickPlaceCan, Door) as TorchRL envs, LIBERO's keys.

:class:`RobosuiteTaskEnv` is an :class:`~torchrl.envs.EnvBase` around one
``robosuite.make(task, robots="Panda", controller OSC_POSE)`` env of the ``libero`` extra's
robosuite 1.4.0. It writes the same keys as :class:`~dlam.envs.libero.LiberoTaskEnv`, plus the
task's privileged object state (what scripted experts read). Frames are flipped vertically
(robosuite renders upside down; unlike LIBERO's protocols there is no training-data
convention to follow, so the frames show the true camera view).

Seeding: robosuite 1.4 draws object placements from numpy's global generator;
``env.set_seed(s)`` seeds it (so episodes of an env seeded with ``s`` repeat across runs).
"""

from __future__ import annotations

import importlib.util
from collections.abc import Sequence
from typing import Any

import numpy as np
import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.data import Bounded, Categorical, Composite, NonTensor, Unbounded
from torchrl.envs import EnvBase

from dlam.envs._rendering import mujoco_camera_pose, rendering_setup_errors
from dlam.envs._robosuite_common import (
    apply_render_flags,
    make_render_context_current,
    proprio_state,
    read_camera,
    reset_gripper_actions,
)
from dlam.keys import INSTRUCTION_KEY, OBJECT_STATE_KEY, STATE_KEY, SUCCESS_KEY, image_key

__all__ = [
    "OBJECT_STATE_KEY",
    "ROBOSUITE_CAMERAS",
    "ROBOSUITE_INSTRUCTIONS",
    "RobosuiteTaskEnv",
    "describe_robosuite_render",
    "make_robosuite_env",
]

#: What to run when robosuite is missing (it comes with the ``libero`` extra).
INSTALL_HINT = 'install the extra with `pip install -e ".[libero]"` (or `make libero`)'
#: Supported tasks and their instructions.
ROBOSUITE_INSTRUCTIONS: dict[str, str] = {
    "Lift": "lift the red cube",
    "Stack": "stack the red cube on the green cube",
    "PickPlaceCan": "pick up the can and place it in its bin",
    "Door": "open the door",
}
#: Cameras of the single-arm Panda scenes.
ROBOSUITE_CAMERAS: tuple[str, ...] = (
    "agentview",
    "robot0_eye_in_hand",
    "frontview",
    "birdview",
    "sideview",
)


class RobosuiteTaskEnv(EnvBase):
    """One robosuite task with a Panda arm as a TorchRL env.

    Keys written at reset and at every step (unbatched; ``H = W = resolution``)::

        ("observation", "image", <camera>)   uint8   [3, H, W]   one per camera, right way up
        ("observation", "state")             float32 [8]         eef pos, eef axis-angle,
                                                                 gripper finger positions
        ("observation", "object_state")      float32 [D]         privileged object state
        language_instruction                 str                 the task's instruction
        success                              bool    [1]         robosuite's _check_success()

    plus ``reward`` ``float32 [1]`` (robosuite's sparse or shaped reward) and ``done`` /
    ``terminated`` / ``truncated`` ``bool [1]``. ``action`` is ``float32 [7]`` in
    ``[-1, 1]`` (OSC end-effector delta pose, gripper: -1 open, +1 close).

    Args:
        task: one of :data:`ROBOSUITE_INSTRUCTIONS` (``"Lift"``, ``"Stack"``,
            ``"PickPlaceCan"``, ``"Door"``).

    Keyword Args:
        cameras: cameras to render, from :data:`ROBOSUITE_CAMERAS`; empty for a state-only
            env. Defaults to ``("agentview", "robot0_eye_in_hand")``.
        resolution: frame size. Defaults to ``128``.
        max_episode_steps: steps before truncation. Defaults to ``200``.
        terminate_on_success: end an episode at its first successful step. Defaults to
            ``False``.
        reward_shaping: robosuite's dense reward instead of the sparse one. Defaults to
            ``False``.
        control_freq: control steps per simulated second. Defaults to ``20``.
        shadows: render shadows. Defaults to ``False``.
        reflections: render reflections. Defaults to ``False``.
        hard_reset: rebuild the simulator at every reset. Defaults to ``False``.
        device: device of the output tensordicts. Defaults to ``"cpu"``.

    Raises:
        ImportError: without the ``libero`` extra (robosuite). ValueError: on an unknown task
            or camera, or a non-positive size. RenderingSetupError: if the GL back end of
            ``MUJOCO_GL`` cannot start (e.g. ``MUJOCO_GL=osmesa`` without libosmesa6).
    """

    def __init__(
        self,
        task: str,
        *,
        cameras: Sequence[str] = ("agentview", "robot0_eye_in_hand"),
        resolution: int = 128,
        max_episode_steps: int = 200,
        terminate_on_success: bool = False,
        reward_shaping: bool = False,
        control_freq: int = 20,
        shadows: bool = False,
        reflections: bool = False,
        hard_reset: bool = False,
        device: str | torch.device = "cpu",
    ) -> None:
        if task not in ROBOSUITE_INSTRUCTIONS:
            raise ValueError(
                f"Unknown robosuite task {task!r}; valid tasks: {list(ROBOSUITE_INSTRUCTIONS)}."
            )
        cameras = tuple(cameras)
        unknown = [camera for camera in cameras if camera not in ROBOSUITE_CAMERAS]
        if unknown or len(set(cameras)) != len(cameras):
            raise ValueError(
                f"cameras must be distinct names from {list(ROBOSUITE_CAMERAS)}, got "
                f"{list(cameras)}."
            )
        if resolution <= 0 or max_episode_steps <= 0:
            raise ValueError(
                "resolution and max_episode_steps must be positive, got "
                f"{resolution} and {max_episode_steps}."
            )
        if importlib.util.find_spec("robosuite") is None:
            raise ImportError(f"robosuite envs need robosuite: {INSTALL_HINT}.")
        import robosuite

        super().__init__(device=device, batch_size=torch.Size([]))
        self.task = task
        self.instruction = ROBOSUITE_INSTRUCTIONS[task]
        self.cameras = cameras
        self.resolution = int(resolution)
        self.max_episode_steps = int(max_episode_steps)
        self.terminate_on_success = bool(terminate_on_success)
        self.shadows, self.reflections = bool(shadows), bool(reflections)
        # robosuite builds its offscreen GL context here (a missing libosmesa6 fails here)
        with rendering_setup_errors():
            self._env = robosuite.make(
                task,
                robots="Panda",
                controller_configs=robosuite.load_controller_config(default_controller="OSC_POSE"),
                has_renderer=False,
                has_offscreen_renderer=bool(cameras),
                use_camera_obs=bool(cameras),
                use_object_obs=True,
                camera_names=list(cameras) or "agentview",
                camera_heights=self.resolution,
                camera_widths=self.resolution,
                reward_shaping=reward_shaping,
                control_freq=control_freq,
                horizon=self.max_episode_steps,
                ignore_done=True,  # truncation is ours
                hard_reset=hard_reset,
            )
            self._elapsed = 0
            obs = self._env.reset()
        self._make_specs(obs)

    @property
    def robosuite_env(self) -> Any:
        """The underlying robosuite env."""
        return self._env

    def _make_specs(self, obs: dict[str, np.ndarray]) -> None:
        low, high = self._env.action_spec
        pixels = Bounded(
            low=0,
            high=255,
            shape=(3, self.resolution, self.resolution),
            dtype=torch.uint8,
            device=self.device,
        )
        observation = Composite(
            state=Unbounded(shape=(8,), dtype=torch.float32, device=self.device),
            object_state=Unbounded(
                shape=obs["object-state"].shape, dtype=torch.float32, device=self.device
            ),
            shape=(),
        )
        if self.cameras:
            observation["image"] = Composite(
                {camera: pixels.clone() for camera in self.cameras}, shape=()
            )
        self.observation_spec = Composite(
            observation=observation,
            **{
                INSTRUCTION_KEY: NonTensor(
                    shape=(), example_data=self.instruction, device=self.device
                ),
                SUCCESS_KEY: Categorical(2, dtype=torch.bool, shape=(1,), device=self.device),
            },
            shape=(),
            device=self.device,
        )
        self.action_spec = Bounded(
            low=torch.as_tensor(low, dtype=torch.float32),
            high=torch.as_tensor(high, dtype=torch.float32),
            shape=(len(low),),
            dtype=torch.float32,
            device=self.device,
        )
        self.reward_spec = Unbounded(shape=(1,), dtype=torch.float32, device=self.device)
        self.done_spec = Composite(
            {
                key: Categorical(2, dtype=torch.bool, shape=(1,), device=self.device)
                for key in ("done", "terminated", "truncated")
            },
            shape=(),
            device=self.device,
        )

    def _read_obs(self, obs: dict[str, np.ndarray]) -> TensorDict:
        success = bool(self._env._check_success())
        out = TensorDict(
            {
                STATE_KEY: proprio_state(obs),
                OBJECT_STATE_KEY: torch.from_numpy(obs["object-state"].astype(np.float32)),
                INSTRUCTION_KEY: self.instruction,
                SUCCESS_KEY: torch.tensor([success]),
            },
            batch_size=[],
        )
        for camera in self.cameras:
            out.set(
                image_key(camera),
                read_camera(obs[f"{camera}_image"], orientation="flip", resolution=self.resolution),
            )
        return out.to(self.device)

    def _reset(self, tensordict: TensorDictBase | None = None, **kwargs: Any) -> TensorDictBase:
        make_render_context_current(self._env.sim)
        obs = self._env.reset()
        make_render_context_current(self._env.sim)  # a hard reset built a new one
        reset_gripper_actions(self._env)
        if self.cameras and apply_render_flags(
            self._env.sim, shadows=self.shadows, reflections=self.reflections
        ):
            # the reset observation was rendered before the flags were set (first reset, or
            # every hard reset: it builds a new render context)
            obs = self._env._get_observations(force_update=True)
        self._elapsed = 0
        out = self._read_obs(obs)
        out.update(self.full_done_spec.zero())
        return out

    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        action = tensordict.get("action").detach().cpu().numpy().astype(np.float64)
        make_render_context_current(self._env.sim)
        obs, reward, _, _ = self._env.step(action)
        self._elapsed += 1
        out = self._read_obs(obs)
        success = bool(out[SUCCESS_KEY])
        terminated = success and self.terminate_on_success
        truncated = not terminated and self._elapsed >= self.max_episode_steps
        out["reward"] = torch.tensor([float(reward)], dtype=torch.float32, device=self.device)
        out["terminated"] = torch.tensor([terminated], device=self.device)
        out["truncated"] = torch.tensor([truncated], device=self.device)
        out["done"] = torch.tensor([terminated or truncated], device=self.device)
        return out

    def _set_seed(self, seed: int | None) -> None:
        if seed is not None:
            np.random.seed(int(seed))

    def close(self, *, raise_if_closed: bool = True) -> None:
        env = self.__dict__.get("_env")
        if env is not None:
            env.close()
            self._env = None
        super().close(raise_if_closed=raise_if_closed)

    def __repr__(self) -> str:
        return (
            f"{type(self).__name__}(task={self.task!r}, cameras={list(self.cameras)}, "
            f"resolution={self.resolution})"
        )


def make_robosuite_env(task: str, *, seed: int | None = 0, **kwargs: Any) -> RobosuiteTaskEnv:
    """Builds :class:`RobosuiteTaskEnv` and seeds it.

    Args:
        task: ``"Lift"``, ``"Stack"``, ``"PickPlaceCan"`` or ``"Door"``.

    Keyword Args:
        seed: seed of numpy's global generator (robosuite's object placements); ``None`` skips
            seeding. Defaults to ``0``.
        **kwargs: keyword arguments of :class:`RobosuiteTaskEnv`.

    Examples:
        >>> env = make_robosuite_env("Lift", cameras=["agentview"], resolution=84)
        >>> env.rollout(3)["next", "observation", "image", "agentview"].shape
        torch.Size([3, 3, 84, 84])
    """
    env = RobosuiteTaskEnv(task, **kwargs)
    if seed is not None:
        env.set_seed(seed)
    return env


def describe_robosuite_render(env: RobosuiteTaskEnv) -> dict[str, Any]:
    """What the frames of a built :class:`RobosuiteTaskEnv` depend on (its render description).

    Returns:
        ``{"simulator": "robosuite", "preset": None, "cameras": {<camera>: {"position",
        "quaternion", "fovy", "body", "orientation": "flip", "resolution": [H, W]}},
        "settings": {"shadows", "reflections"}}``; poses are read back from the MuJoCo model.
    """
    model = env._env.sim.model._model
    return {
        "simulator": "robosuite",
        "preset": None,
        "cameras": {
            camera: {
                **mujoco_camera_pose(model, camera),
                "orientation": "flip",
                "resolution": [env.resolution, env.resolution],
            }
            for camera in env.cameras
        },
        "settings": {"shadows": env.shadows, "reflections": env.reflections},
    }
