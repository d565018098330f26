"""LIBERO suites as TorchRL envs: two cameras, 8-dim state, instruction, success, init states.

:class:`LiberoTaskEnv` subclasses TorchRL's own :class:`torchrl.envs.LiberoEnv` (which works
with the ``libero`` extra's stack: robosuite 1.4.0, rlinf-libero 0.1.3, mujoco 3.3.0): it
keeps TorchRL's suite / task lookup, init-state loading and selection, action spec, success,
termination and truncation, and changes what differs in dlam:

- keys: every camera under ``("observation", "image", <camera>)`` (TorchRL writes
  ``("observation", "image")`` and ``("observation", "wrist_image")``), the 8-dim state of
  the openpi / LeRobot convention (TorchRL concatenates the raw quaternion: 9 dims);
- images rotated by 180 degrees (LIBERO renders upside down; the 180-degree rotation is the
  convention of the openpi / OpenVLA / LeRobot training data) and resized from the render
  size to ``resolution``;
- render-speed switches (shadows, reflections, soft resets) applied after every reset;
- the dummy-action wait of the protocols (``num_steps_wait`` steps of ``[0] * 6 + [-1]``
  after the init state is set; they do not count towards ``max_episode_steps``, as in the
  openpi and OpenVLA evaluation loops, whose limit is ``max_steps + num_steps_wait``);
- clear errors (with the install / set-up command) when the extra or its set-up is missing;
- optional privileged simulator state for scripted experts (``privileged=True``): the pose of
  every object, fixture and region of the scene and which objects the gripper holds;
- no rendering at all with ``cameras=()`` (physics and control only: ~20 ms a step of the raw
  env on one server CPU core, against ~120 ms there with two 128 px cameras).

Protocol presets (:data:`LIBERO_PRESETS`, read from ``configs/env/libero*.yaml``) fix step
limits per suite, render and output sizes, the wait and the seed.
"""

from __future__ import annotations

import importlib.util
import os
from collections.abc import Mapping, Sequence
from typing import Any, Literal

import mujoco
import numpy as np
import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.data import Bounded, Categorical, Composite, NonTensor, Unbounded
from torchrl.envs import LiberoEnv
from torchrl.envs.libs.libero import _LiberoEnvMeta

from dlam.configs import load_yaml
from dlam.envs._rendering import mujoco_camera_pose, rendering_setup_errors
from dlam.envs._robosuite_common import (
    apply_render_flags,
    make_render_context_current,
    proprio_state,
    read_camera,
    reset_gripper_actions,
)
from dlam.envs.libero_config import (
    CONFIG_ENV,
    INSTALL_HINT,
    LiberoSetupError,
    check_libero_setup,
    libero_config_dir,
)
from dlam.keys import (
    INSTRUCTION_KEY,
    OBJECT_GRASPED_KEY,
    OBJECT_POSE_KEY,
    STATE_KEY,
    SUCCESS_KEY,
    image_key,
)
from dlam.registry import Registry

__all__ = [
    "LIBERO_CAMERAS",
    "LIBERO_PRESETS",
    "LIBERO_SUITES",
    "OBJECT_GRASPED_KEY",
    "OBJECT_POSE_KEY",
    "LiberoTaskEnv",
    "describe_libero_render",
    "libero_render_description",
    "libero_suite_tasks",
    "make_libero_env",
    "make_libero_env_from_preset",
]

#: The five LIBERO suites and their task counts.
LIBERO_SUITES: dict[str, int] = {
    "libero_spatial": 10,
    "libero_object": 10,
    "libero_goal": 10,
    "libero_10": 10,
    "libero_90": 90,
}
#: Cameras of every LIBERO scene: third-person agent view and the wrist camera.
LIBERO_CAMERAS: tuple[str, str] = ("agentview", "robot0_eye_in_hand")
#: The protocols' dummy action: zero end-effector delta, gripper open.
DUMMY_ACTION: tuple[float, ...] = (0.0,) * 6 + (-1.0,)

#: The hydra config of each protocol preset under ``dlam/configs/env/``, in table order.
_PRESET_CONFIGS: dict[str, str] = {
    "default": "libero",  # data collection: both cameras at 128 px, fast rendering
    "openpi": "libero_openpi",  # openpi / OpenVLA: render 256, rotate 180, resize 224
    "univla": "libero_univla",  # UniVLA: longer step limits, none for libero_90
    "lerobot": "libero_lerobot",  # LeRobot: 256 px, 280 steps for libero_spatial
}
#: Protocol presets (keyword arguments of :func:`make_libero_env`; ``max_episode_steps`` is
#: per suite), read from their hydra configs ``dlam/configs/env/libero*.yaml``, the one place
#: they are written, less ``_target_`` and the per-call ``suite``, ``task_id`` and
#: ``init_state_id``. The files' comments give each protocol. The evaluation protocols keep
#: robosuite's rendering (shadows, reflections) so that frames look like the demonstrations the
#: policies were trained on; only ``default`` (data collection) uses the fast settings.
LIBERO_PRESETS: Registry[dict[str, Any]] = Registry(
    "LIBERO preset",
    {
        name: load_yaml("env", file, drop=("_target_", "suite", "task_id", "init_state_id"))
        for name, file in _PRESET_CONFIGS.items()
    },
    plural="presets",  # errors read "unknown LIBERO preset ...; valid presets: [...]"
)


def _require_libero() -> None:
    """Points LIBERO at our config folder and checks that the extra is installed and set up.

    Raises:
        ImportError: if the ``libero`` extra is not installed (with the install hint).
        LiberoSetupError: if the set-up step has not been run (with the command to run).
    """
    missing = [
        name for name in ("robosuite", "libero", "bddl") if importlib.util.find_spec(name) is None
    ]
    if missing:
        raise ImportError(f"LIBERO envs need {missing}: {INSTALL_HINT}.")
    # LIBERO reads its config folder from this variable when it is first imported
    os.environ.setdefault(CONFIG_ENV, str(libero_config_dir()))
    problems = check_libero_setup()
    if problems:
        raise LiberoSetupError(
            "LIBERO is installed but not set up (" + "; ".join(problems) + f"): {INSTALL_HINT}."
        )


def _check_suite_task(suite: str, task_id: int) -> None:
    if suite not in LIBERO_SUITES:
        raise ValueError(f"Unknown LIBERO suite {suite!r}; valid suites: {list(LIBERO_SUITES)}.")
    if not isinstance(task_id, int | np.integer) or not 0 <= task_id < LIBERO_SUITES[suite]:
        raise ValueError(
            f"task_id must be an int in [0, {LIBERO_SUITES[suite]}) for {suite!r}, got {task_id!r}."
        )


def libero_suite_tasks(suite: str) -> list[str]:
    """The language instructions of a suite's tasks, in task-id order.

    Raises:
        ValueError: on an unknown suite. ImportError / LiberoSetupError: see
            :func:`make_libero_env`.
    """
    _check_suite_task(suite, 0)
    _require_libero()
    from libero.libero import benchmark

    tasks = benchmark.get_benchmark_dict()[suite]()
    return [str(tasks.get_task(i).language) for i in range(tasks.n_tasks)]


class _SingleEnvMeta(_LiberoEnvMeta):
    """Rejects ``num_workers`` / ``num_envs`` (TorchRL's metaclass drops them for subclasses)."""

    def __call__(cls, *args: Any, **kwargs: Any):
        for name in ("num_workers", "num_envs"):
            if kwargs.get(name) not in (None, 1):
                raise TypeError(
                    f"{cls.__name__} is one env; got {name}={kwargs[name]}. For several, use "
                    "ParallelEnv(n, functools.partial(make_libero_env, suite, task_id, ...))."
                )
        return super().__call__(*args, **kwargs)


class LiberoTaskEnv(LiberoEnv, metaclass=_SingleEnvMeta):
    """One LIBERO task as a TorchRL env (a :class:`torchrl.envs.LiberoEnv` with dlam keys).

    Keys written at reset and at every step (unbatched; ``H = W = resolution``)::

        ("observation", "image", <camera>)   uint8   [3, H, W]   one per camera, rotated 180°
        ("observation", "state")             float32 [8]         eef pos, eef axis-angle,
                                                                 gripper finger positions
        language_instruction                 str                 the task's instruction
        success                              bool    [1]         the task's BDDL goal holds
        init_state_id                        int64   []          init state of the episode

    and with ``privileged=True`` (simulator state for scripted experts, not for policies)::

        ("observation", "object_pose", <name>)     float32 [7]   world position [3] and
                                                                 quaternion (x, y, z, w) [4]
                                                                 of every object, fixture
                                                                 and region site (BDDL names)
        ("observation", "object_grasped", <obj>)   bool    [1]   both fingers (pads or
                                                                 links) touch movable
                                                                 object ``obj``

    (object and fixture poses are their root bodies' frames, regions their sites' frames).

    plus ``reward`` (``float32 [1]``, 1 on success) and ``done`` / ``terminated`` (success) /
    ``truncated`` (step limit) ``bool [1]``. ``action`` is ``float32 [7]`` in ``[-1, 1]``
    (OSC end-effector delta pose, gripper: -1 open, +1 close).

    Reset: robosuite reset (soft unless ``hard_reset``), render flags, init state number
    ``init_state_id`` (mode ``"fixed"``) or the next one in order (``"cycle"``: 50 resets
    walk the 50 fixed init states, the protocols' trials) or a random one (``"random"``), or
    no fixed init state at all (``"sampled"``: the objects keep the placement that LIBERO's
    reset draws from the task's BDDL regions with numpy's global generator, which
    ``set_seed`` seeds; ``init_state_id`` is then ``-1``). Demonstrations made from sampled
    placements leave the 50 evaluation init states unseen. Then ``num_steps_wait`` dummy
    steps. The step limit counts policy steps only.

    An init state holds the movable objects and the robot (the simulator's ``qpos``/``qvel``),
    not the fixtures (a stove, a cabinet...): LIBERO places those at every reset, within a
    few centimetres, with numpy's global generator. Seed the env (``set_seed``) before a reset
    whose outcome must not depend on the episodes before it; the evaluation and the collection
    seed every episode.

    LIBERO reads its config folder from ``$LIBERO_CONFIG_PATH`` when first imported; unless it
    is set, building an env sets it to the folder :mod:`dlam.envs.libero_setup` writes
    (``<venv>/libero``).

    Args:
        suite: one of :data:`LIBERO_SUITES`.
        task_id: task index in the suite.

    Keyword Args:
        cameras: cameras to render, from :data:`LIBERO_CAMERAS`. Defaults to both. ``()``
            renders nothing (no image keys; for scripted experts on privileged state).
        resolution: output frame size. Defaults to ``128``.
        render_size: rendered frame size (resized to ``resolution``). Defaults to
            ``resolution``.
        init_state_mode: ``"fixed"``, ``"cycle"``, ``"random"`` or ``"sampled"``. Defaults
            to ``"fixed"``.
        init_state_id: the init state of ``"fixed"`` mode. Defaults to ``0``.
        num_steps_wait: dummy-action steps after each reset. Defaults to ``10``.
        max_episode_steps: policy steps before truncation. Defaults to ``220``.
        shadows: render shadows. Defaults to ``False`` (about 1.7x faster per step).
        reflections: render reflections. Defaults to ``False``.
        hard_reset: rebuild the simulator at every reset (robosuite's default; 3-5 s instead
            of 0.2-0.3 s). Defaults to ``False``.
        privileged: also write the privileged simulator state (object poses and grasps, see
            above). Defaults to ``False``.
        device: device of the output tensordicts. Defaults to ``"cpu"``.

    Raises:
        ImportError: without the ``libero`` extra. LiberoSetupError: if its set-up step has
            not been run. ValueError: on an unknown suite, task id, camera or init state.
            RenderingSetupError: if the GL back end of ``MUJOCO_GL`` cannot start (e.g.
            ``MUJOCO_GL=osmesa`` without libosmesa6).
    """

    def __init__(
        self,
        suite: str,
        task_id: int,
        *,
        cameras: Sequence[str] = LIBERO_CAMERAS,
        resolution: int = 128,
        render_size: int | None = None,
        init_state_mode: Literal["fixed", "cycle", "random", "sampled"] = "fixed",
        init_state_id: int = 0,
        num_steps_wait: int = 10,
        max_episode_steps: int = 220,
        shadows: bool = False,
        reflections: bool = False,
        hard_reset: bool = False,
        privileged: bool = False,
        device: str | torch.device = "cpu",
    ) -> None:
        _check_suite_task(suite, task_id)
        cameras = tuple(cameras)
        unknown = [camera for camera in cameras if camera not in LIBERO_CAMERAS]
        if unknown or len(set(cameras)) != len(cameras):
            raise ValueError(
                f"cameras must be distinct names from {list(LIBERO_CAMERAS)} (or none), got "
                f"{list(cameras)}."
            )
        render_size = resolution if render_size is None else render_size
        for name, value in (
            ("resolution", resolution),
            ("render_size", render_size),
            ("max_episode_steps", max_episode_steps),
        ):
            if value <= 0:
                raise ValueError(f"{name} must be positive, got {value}.")
        if num_steps_wait < 0:
            raise ValueError(f"num_steps_wait must be >= 0, got {num_steps_wait}.")
        _require_libero()
        self.cameras = cameras
        self.resolution = int(resolution)
        self.render_size = int(render_size)
        self.shadows = bool(shadows)
        self.reflections = bool(reflections)
        self.hard_reset = bool(hard_reset)
        self.privileged = bool(privileged)
        # LIBERO's OffScreenRenderEnv builds robosuite's offscreen GL context here
        with rendering_setup_errors():
            super().__init__(
                suite,
                task_id,
                camera_height=self.render_size,
                camera_width=self.render_size,
                env_kwargs={
                    # LIBERO always builds an offscreen renderer; without cameras nothing renders
                    "camera_names": list(cameras) or [LIBERO_CAMERAS[0]],
                    "use_camera_obs": bool(cameras),
                    "hard_reset": self.hard_reset,
                    # robosuite's own horizon must not end an episode before ours does
                    "horizon": max_episode_steps + num_steps_wait + 1,
                },
                # TorchRL's LiberoEnv knows no "sampled" mode; _select_init_state handles it
                init_state_mode="random" if init_state_mode == "sampled" else init_state_mode,
                init_state_id=init_state_id,
                camera=(cameras or LIBERO_CAMERAS)[0],
                max_episode_steps=max_episode_steps,
                settle_steps=num_steps_wait,
                device=device,
            )
        self.init_state_mode = init_state_mode
        if not 0 <= self.init_state_id < len(self.init_states):
            raise ValueError(
                f"init_state_id must be in [0, {len(self.init_states)}) for {suite!r} task "
                f"{task_id}, got {self.init_state_id}."
            )

    @property
    def num_steps_wait(self) -> int:
        """Dummy-action steps after each reset."""
        return self.settle_steps

    @property
    def num_init_states(self) -> int:
        """Number of fixed init states of the task (50 in the standard suites)."""
        return len(self.init_states)

    @property
    def robosuite_env(self) -> Any:
        """The underlying robosuite env (``OffScreenRenderEnv.env``)."""
        return self._env.env

    @property
    def parsed_problem(self) -> dict[str, Any]:
        """The task's parsed BDDL problem (``goal_state``, ``objects``, ``regions``, ...)."""
        return self.robosuite_env.parsed_problem

    def pose_names(self) -> list[str]:
        """Names under ``("observation", "object_pose")``: objects, fixtures, region sites."""
        env = self.robosuite_env
        return [*env.objects_dict, *env.fixtures_dict, *env.object_sites_dict]

    def _read_privileged(self) -> TensorDict:
        """``object_pose`` and ``object_grasped`` entries of the current simulator state."""
        env = self.robosuite_env
        data = env.sim.data
        poses = {}
        for name in (*env.objects_dict, *env.fixtures_dict):
            body = env.obj_body_id[name]
            # mujoco quaternions are (w, x, y, z); robosuite's convention is (x, y, z, w)
            quat = np.roll(data.body_xquat[body], -1)
            poses[name] = np.concatenate([data.body_xpos[body], quat])
        for name in env.object_sites_dict:
            quat = _matrix_to_quat(data.get_site_xmat(name))
            poses[name] = np.concatenate([data.get_site_xpos(name), quat])
        touched = _geoms_touched_by_pads(env)
        grasped = {
            name: torch.tensor([bool(touched[0] & ids and touched[1] & ids)])
            for name, ids in self._object_geom_ids.items()
        }
        return TensorDict(
            {
                "object_pose": {
                    name: torch.from_numpy(pose.astype(np.float32)) for name, pose in poses.items()
                },
                "object_grasped": grasped,
            },
            batch_size=[],
        )

    @property
    def _object_geom_ids(self) -> dict[str, set[int]]:
        """Contact geom ids of every movable object (cached per simulator)."""
        env = self.robosuite_env
        cache = getattr(self, "_geom_id_cache", None)
        if cache is None or cache[0] is not env.sim:
            model = env.sim.model
            ids = {
                name: {model.geom_name2id(geom) for geom in obj.contact_geoms}
                for name, obj in env.objects_dict.items()
            }
            cache = (env.sim, ids)
            self._geom_id_cache = cache
        return cache[1]

    def set_init_state_id(self, index: int) -> None:
        """Makes the following resets use init state ``index`` (switches to ``"fixed"`` mode).

        Raises:
            ValueError: if ``index`` is out of range.
        """
        if not 0 <= index < len(self.init_states):
            raise ValueError(
                f"init state index must be in [0, {len(self.init_states)}), got {index}."
            )
        self.init_state_mode = "fixed"
        self.init_state_id = int(index)

    def _select_init_state(self) -> np.ndarray | None:
        if self.init_state_mode == "sampled":
            self._current_init_state_index = None
            return None
        return super()._select_init_state()

    def _make_specs(self, env: Any) -> None:
        low, high = env.env.action_spec
        self._action_dim = len(low)
        pixels = Bounded(
            low=0,
            high=255,
            shape=(3, self.resolution, self.resolution),
            dtype=torch.uint8,
            device=self.device,
        )
        observation = {
            "image": Composite({camera: pixels.clone() for camera in self.cameras}, shape=()),
            "state": Unbounded(shape=(8,), dtype=torch.float32, device=self.device),
        }
        if not self.cameras:
            del observation["image"]
        if self.privileged:
            pose = Unbounded(shape=(7,), dtype=torch.float32, device=self.device)
            flag = Categorical(2, dtype=torch.bool, shape=(1,), device=self.device)
            observation["object_pose"] = Composite(
                {name: pose.clone() for name in self.pose_names()}, shape=()
            )
            observation["object_grasped"] = Composite(
                {name: flag.clone() for name in env.env.objects_dict}, shape=()
            )
        self.observation_spec = Composite(
            observation=Composite(observation, shape=()),
            **{
                INSTRUCTION_KEY: NonTensor(
                    shape=(), example_data=self.instruction or "", device=self.device
                ),
                SUCCESS_KEY: Categorical(2, dtype=torch.bool, shape=(1,), device=self.device),
                "init_state_id": Unbounded(shape=(), dtype=torch.int64, device=self.device),
            },
            shape=(),
            device=self.device,
        )
        self.action_spec = Bounded(
            low=torch.as_tensor(low, dtype=torch.float32),
            high=torch.as_tensor(high, dtype=torch.float32),
            shape=(self._action_dim,),
            dtype=torch.float32,
            device=self.device,
        )
        self.reward_spec = Bounded(low=0.0, high=1.0, shape=(1,), device=self.device)
        self.done_spec = Composite(
            {
                key: Categorical(2, dtype=torch.bool, shape=(1,), device=self.device)
                for key in ("done", "terminated", "truncated")
            },
            shape=(),
            device=self.device,
        )

    def _read_obs(self, obs: dict, *, success: bool) -> TensorDict:
        out = TensorDict(
            {
                STATE_KEY: proprio_state(obs),
                INSTRUCTION_KEY: self.instruction,
                SUCCESS_KEY: torch.tensor([success], dtype=torch.bool),
                "init_state_id": torch.tensor(
                    -1 if self._current_init_state_index is None else self._current_init_state_index
                ),
            },
            batch_size=[],
        )
        for camera in self.cameras:
            out.set(
                image_key(camera),
                read_camera(
                    obs[f"{camera}_image"], orientation="rotate180", resolution=self.resolution
                ),
            )
        if self.privileged:
            out.get("observation").update(self._read_privileged())
        return out.to(self.device) if self.device is not None else out

    def _reset(self, tensordict: TensorDictBase | None = None, **kwargs: Any) -> TensorDictBase:
        if not self.hard_reset:
            make_render_context_current(self._env.sim)
        self._env.reset()
        make_render_context_current(self._env.sim)  # a hard reset built a new one
        reset_gripper_actions(self.robosuite_env)
        apply_render_flags(self._env.sim, shadows=self.shadows, reflections=self.reflections)
        init_state = self._select_init_state()
        if init_state is None:  # "sampled": keep the reset's placement (re-read after the flags)
            init_state = self._env.get_sim_state()
        obs = self._env.set_init_state(init_state)
        dummy = np.asarray(DUMMY_ACTION[: self._action_dim], dtype=np.float64)
        for _ in range(self.settle_steps):
            obs, _, _, _ = self._env.step(dummy)
        self._elapsed = 0
        self._episode_count += 1
        out = self._read_obs(obs, success=bool(self._env.check_success()))
        out.update(self.full_done_spec.zero())
        return out

    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        make_render_context_current(self._env.sim)
        return super()._step(tensordict)

    def __repr__(self) -> str:
        return (
            f"{type(self).__name__}(suite={self.task_suite!r}, task_id={self.task_id}, "
            f"cameras={list(self.cameras)}, resolution={self.resolution})"
        )


def _matrix_to_quat(matrix: np.ndarray) -> np.ndarray:
    """``(x, y, z, w)`` quaternion ``[4]`` of a rotation matrix ``[3, 3]`` (or ``[9]``)."""
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, np.asarray(matrix, dtype=np.float64).reshape(9))
    return np.roll(quat, -1)


def _geoms_touched_by_pads(robosuite_env: Any) -> tuple[set[int], set[int]]:
    """Geom ids in contact with the left and with the right finger (pad or link) of robot 0."""
    sim = robosuite_env.sim
    gripper = robosuite_env.robots[0].gripper
    pads = []
    for group in ("left_finger", "right_finger"):
        names = gripper.important_geoms[group]
        pads.append({sim.model.geom_name2id(name) for name in names})
    touched: tuple[set[int], set[int]] = (set(), set())
    for contact in sim.data.contact[: sim.data.ncon]:
        for pad, other in ((contact.geom1, contact.geom2), (contact.geom2, contact.geom1)):
            for side in (0, 1):
                if pad in pads[side]:
                    touched[side].add(other)
    return touched


def make_libero_env(
    suite: str,
    task_id: int = 0,
    *,
    max_episode_steps: int | Mapping[str, int] = 220,
    seed: int | None = 7,
    **kwargs: Any,
) -> LiberoTaskEnv:
    """Builds :class:`LiberoTaskEnv` for one task and seeds it.

    Args:
        suite: one of :data:`LIBERO_SUITES`.
        task_id: task index in the suite. Defaults to ``0``.

    Keyword Args:
        max_episode_steps: the step limit, or ``{suite: limit}`` (as the presets give it).
            Defaults to ``220``.
        seed: passed to ``env.set_seed`` (LIBERO seeds numpy's global generator with it);
            ``None`` skips seeding. Defaults to ``7`` (the openpi protocol).
        **kwargs: keyword arguments of :class:`LiberoTaskEnv`.

    Raises:
        ValueError: on an unknown suite / task id, or a step-limit mapping without ``suite``.
        ImportError, LiberoSetupError: see :class:`LiberoTaskEnv`.

    Examples:
        >>> env = make_libero_env("libero_spatial", 0, resolution=128)
        >>> env.reset()["observation", "image", "agentview"].shape
        torch.Size([3, 128, 128])
    """
    _check_suite_task(suite, task_id)
    if isinstance(max_episode_steps, Mapping):
        if suite not in max_episode_steps:
            raise ValueError(f"The step limits {dict(max_episode_steps)} have none for {suite!r}.")
        max_episode_steps = max_episode_steps[suite]
    env = LiberoTaskEnv(suite, task_id, max_episode_steps=int(max_episode_steps), **kwargs)
    if seed is not None:
        env.set_seed(seed)
    return env


def make_libero_env_from_preset(
    preset: str, suite: str, task_id: int = 0, **overrides: Any
) -> LiberoTaskEnv:
    """Builds :func:`make_libero_env` with a protocol preset of :data:`LIBERO_PRESETS`.

    Args:
        preset: ``"default"``, ``"openpi"``, ``"univla"`` or ``"lerobot"``.
        suite: the LIBERO suite.
        task_id: task index in the suite. Defaults to ``0``.

    Keyword Args:
        **overrides: keyword arguments of :func:`make_libero_env` replacing the preset's.

    Raises:
        ValueError: on an unknown preset (the message lists the valid ones).
    """
    return make_libero_env(suite, task_id, **{**LIBERO_PRESETS[preset], **overrides})


def libero_render_description(
    cameras: Sequence[str],
    *,
    resolution: int,
    render_size: int | None = None,
    shadows: bool = False,
    reflections: bool = False,
    preset: str | None = None,
    poses: Mapping[str, Mapping[str, Any]] | None = None,
) -> dict[str, Any]:
    """The render description of LIBERO envs built with these settings (no simulator needed).

    Args:
        cameras: the rendered cameras.

    Keyword Args:
        resolution: the stored frame size.
        render_size: the rendered size, resized to ``resolution`` (``None``: ``resolution``).
        shadows, reflections: robosuite's render switches.
        preset: the :data:`LIBERO_PRESETS` name (recorded, not compared).
        poses: ``{camera: mujoco_camera_pose(...)}`` read from a built scene; ``None``
            describes the settings only (what an evaluation knows before building a scene,
            whose camera poses the task's scene file fixes).

    Returns:
        ``{"simulator": "libero", "preset", "cameras": {<camera>: {["position", "quaternion",
        "fovy", "body",] "orientation": "rotate180", "resolution": [H, W]}}, "settings":
        {"shadows", "reflections", "render_size": [h, w]}}``.
    """
    size = int(resolution if render_size is None else render_size)
    return {
        "simulator": "libero",
        "preset": preset,
        "cameras": {
            camera: {
                **(dict(poses[camera]) if poses is not None else {}),
                "orientation": "rotate180",
                "resolution": [int(resolution), int(resolution)],
            }
            for camera in cameras
        },
        "settings": {
            "shadows": bool(shadows),
            "reflections": bool(reflections),
            "render_size": [size, size],
        },
    }


def describe_libero_render(env: LiberoTaskEnv, *, preset: str | None = None) -> dict[str, Any]:
    """What the frames of a built :class:`LiberoTaskEnv` depend on (its render description).

    :func:`libero_render_description` of the env's settings, with the camera poses read back
    from its scene's MuJoCo model.

    Keyword Args:
        preset: the :data:`LIBERO_PRESETS` name the env was built with (recorded only).
    """
    model = env.robosuite_env.sim.model._model
    return libero_render_description(
        env.cameras,
        resolution=env.resolution,
        render_size=env.render_size,
        shadows=env.shadows,
        reflections=env.reflections,
        preset=preset,
        poses={camera: mujoco_camera_pose(model, camera) for camera in env.cameras},
    )
