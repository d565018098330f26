"""The ``libero`` collection source: LIBERO-Object / -Spatial pick-and-place expert rollouts."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from functools import partial
from pathlib import Path
from typing import Any

from dlam.data.collect.base import COLLECTION_SOURCES, CollectOptions
from dlam.data.collect.expert_rollouts import ExpertSource, collect_expert_rollouts

__all__ = [
    "LIBERO_ACTION_DIM",
    "LIBERO_DEFAULTS",
    "LIBERO_EXPERT_SUITES",
    "LIBERO_FPS",
    "collect_libero",
    "libero_task_name",
]

#: Frame rate of LIBERO rollouts: one frame per control step (LIBERO controls at 20 Hz).
LIBERO_FPS = 20.0
#: Action size of LIBERO's OSC_POSE controller: delta position, delta rotation, gripper.
LIBERO_ACTION_DIM = 7
#: The LIBERO suites with a scripted expert (:class:`dlam.envs.LiberoPickPlaceExpert`).
LIBERO_EXPERT_SUITES: tuple[str, ...] = ("libero_object", "libero_spatial")
#: The defaults of the shared options: agentview and the wrist camera, 20 Hz; the step limit
#: ``None`` is the preset's for the suite.
LIBERO_DEFAULTS: dict[str, Any] = {
    "cameras": ("agentview", "robot0_eye_in_hand"),
    "fps": LIBERO_FPS,
}


def libero_task_name(suite: str, task_id: int) -> str:
    """The dataset task name of a LIBERO task: ``"<suite>/<task_id>"`` (e.g. ``"libero_object/3"``).

    The same key as the LIBERO policy-evaluation results
    (:func:`dlam.eval.libero_protocol.libero_task_key`); the task's language is the episode's
    instruction.
    """
    return f"{suite}/{task_id}"


@COLLECTION_SOURCES.register("libero")
def collect_libero(
    path: str | Path,
    *,
    suite: str = "libero_object",
    task_ids: Sequence[int] | None = None,
    render_size: int | None = None,
    env_preset: str = "default",
    preset: str | None = None,
    init_states: str = "fixed",
    action_noise_std: float | Sequence[float] = 0.0,
    action_noise_hold_steps: int = 1,
    make_env: Callable[..., Any] | None = None,
    make_expert: Callable[[Any], Any] | None = None,
    **options: Any,
) -> Path:
    """Rolls the LIBERO pick-and-place expert over a suite's tasks into a dataset.

    The same loop and layout as :func:`~dlam.data.collect_metaworld`. Episode ``e`` of task
    ``i`` runs in a fresh :class:`~dlam.envs.LiberoTaskEnv` built with the ``preset``'s
    settings (the ``default`` preset: fast rendering, soft resets, the 10-step dummy-action
    wait), seeded with ``episode_seed(seed, task, e)`` and started from the task's fixed init
    state ``e % num_init_states`` (50 per task: episodes ``0 .. 49`` are the 50 init states of
    the evaluation protocols) or, with ``init_states="sampled"``, from a placement that LIBERO
    draws from the task's BDDL regions with that seed (policy demonstrations that leave the
    evaluation's init states unseen), driven by :class:`~dlam.envs.LiberoPickPlaceExpert`.
    LIBERO ends an episode at its first success (``terminated``; as
    :func:`~dlam.data.collect_robosuite`'s default ``terminate_on_success=True``) or at the
    step limit (``truncated``).

    Tasks are named ``"<suite>/<task_id>"`` (:func:`libero_task_name`, the key of the LIBERO
    evaluation results); each episode's instruction is its task's language instruction
    (``"pick up the alphabet soup and place it in the basket"``), also listed in
    ``metadata["info"]["instructions"]``. Stored per frame: the cameras uint8
    ``[T, 3, H, W]`` (rotated the right way up), ``action`` float32 ``[T, 7]`` (OSC delta
    pose + gripper), ``("observation", "state")`` float32 ``[T, 8]``. The expert reads
    privileged keys (``("observation", "object_pose" | "object_grasped", <name>)``, named
    per task); they are not stored (:func:`~dlam.data.episode_from_rollout` keeps only the
    cameras, actions, state, success and instruction), so episodes of every task stack.

    Args:
        path (str or Path): dataset directory to write.

    Keyword Args:
        suite (str, optional): a suite with an expert, :data:`LIBERO_EXPERT_SUITES`.
            Defaults to ``"libero_object"``.
        task_ids (sequence of int, optional): task ids in the suite; all (10) by default.
        render_size (int, optional): rendered frame size, resized to ``resolution``;
            ``None``: render at ``resolution`` (fastest).
        env_preset (str, optional): the :data:`dlam.envs.LIBERO_PRESETS` entry giving the
            render switches (shadows, reflections), the wait and the step limits; ``openpi``
            collects with the openpi evaluation's rendering. Recorded in
            ``metadata["render"]["preset"]`` and ``metadata["info"]["preset"]``. Defaults to
            ``"default"`` (the fast render settings).
        preset (str, optional): the former name of ``env_preset`` (``data.preset=openpi``
            still works); ``None``: ``env_preset``. Giving both, differently, raises.
        init_states (str, optional): ``"fixed"`` (episode ``e`` from init state
            ``e % num_init_states``) or ``"sampled"`` (a fresh seeded placement per episode).
            Defaults to ``"fixed"``.
        action_noise_std (float or sequence of float, optional): Gaussian noise added to the
            expert's actions before they are clipped to ``[-1, 1]``, one standard deviation or
            one per action dimension (7: OSC delta position (5 cm per unit), rotation,
            gripper), drawn from a generator seeded with the episode's seed
            (:class:`~dlam.envs.experts.noise.HeldGaussianNoise`). The expert reads the state
            at every step, so it corrects the drift. Defaults to ``0.0``.
        action_noise_hold_steps (int, optional): steps each noise draw is held for (1: white
            noise). Defaults to ``1``.
        make_env (callable, optional): env factory with the signature of
            ``dlam.envs.make_libero_env`` (default: that one); it gets ``privileged=True``.
        make_expert (callable, optional): ``make_expert(env) -> policy`` (default:
            ``LiberoPickPlaceExpert.from_env``).
        **options: the shared :class:`~dlam.data.CollectOptions`; unset ones from
            :data:`LIBERO_DEFAULTS`. Cameras come from :data:`dlam.envs.LIBERO_CAMERAS`;
            ``max_episode_steps=None`` is the preset's limit for the suite (``default``: 280
            for Object, 220 for Spatial; the expert needs 110-170 on average).

    Returns:
        The dataset path; with the default ``make_env`` its ``metadata["render"]`` is
        :func:`~dlam.envs.libero.describe_libero_render` of the envs.

    Raises:
        ValueError: on an unknown suite, preset or ``init_states``, ``preset`` and
            ``env_preset`` both given and different, a suite without an expert, a task id
            outside the suite (the messages list the valid values), a negative noise level, a
            noise hold below 1 step or a list of noise levels not of length 7.
        ImportError: without the ``libero`` extra, with the install command (raised before
            anything is written). LiberoSetupError: if its set-up step has not been run.
    """
    if preset is not None and env_preset not in ("default", preset):
        raise ValueError(
            f"preset={preset!r} and env_preset={env_preset!r}: preset is the former name of "
            "env_preset; give only env_preset."
        )
    preset = env_preset if preset is None else preset
    opts = CollectOptions.create(path, LIBERO_DEFAULTS, options)
    if opts.finished():
        return opts.path
    from dlam.envs import (
        LIBERO_PRESETS,
        LIBERO_SUITES,
        LiberoPickPlaceExpert,
        libero_suite_tasks,
        make_libero_env,
    )

    if suite not in LIBERO_SUITES:
        raise ValueError(f"Unknown LIBERO suite {suite!r}; valid suites: {list(LIBERO_SUITES)}.")
    if suite not in LIBERO_EXPERT_SUITES:
        raise ValueError(
            f"No LIBERO expert for suite {suite!r} (its tasks are not all one pick-and-place); "
            f"suites with an expert: {list(LIBERO_EXPERT_SUITES)}."
        )
    if init_states not in ("fixed", "sampled"):
        raise ValueError(f"init_states must be 'fixed' or 'sampled', got {init_states!r}.")
    n_tasks = LIBERO_SUITES[suite]
    ids = list(range(n_tasks)) if task_ids is None else [int(t) for t in task_ids]
    bad = [t for t in ids if not 0 <= t < n_tasks]
    if bad or len(set(ids)) != len(ids):
        raise ValueError(
            f"task_ids must be distinct ids in [0, {n_tasks}) for {suite!r}, got {list(task_ids)}."
        )
    if preset not in LIBERO_PRESETS:
        raise ValueError(
            f"Unknown LIBERO preset {preset!r}; valid presets: {list(LIBERO_PRESETS)}."
        )
    from dlam.envs.experts.noise import HeldGaussianNoise, NoisyExpert

    checked = HeldGaussianNoise(action_noise_std, hold_steps=action_noise_hold_steps)
    if checked.std.ndim == 1 and checked.std.numel() != LIBERO_ACTION_DIM:
        raise ValueError(
            f"action_noise_std has {checked.std.numel()} values; LIBERO actions have "
            f"{LIBERO_ACTION_DIM} (OSC delta position [3], rotation [3], gripper [1])."
        )
    from dlam.envs.libero import describe_libero_render

    describe = None if make_env is not None else partial(describe_libero_render, preset=preset)
    make_env = make_env or make_libero_env
    make_expert = make_expert or LiberoPickPlaceExpert.from_env
    settings = dict(LIBERO_PRESETS[preset])
    limit = settings.pop("max_episode_steps")
    steps = int(limit[suite] if opts.max_episode_steps is None else opts.max_episode_steps)
    settings.update(
        cameras=tuple(opts.cameras),
        resolution=opts.resolution,
        render_size=opts.resolution if render_size is None else render_size,
        init_state_mode=init_states,
        privileged=True,
    )
    settings.pop("init_state_id", None)
    settings.pop("seed", None)
    # the language of every task; checks the extra and its set-up before anything is written
    languages = libero_suite_tasks(suite)
    task_of = {libero_task_name(suite, t): t for t in ids}

    def env_for(task: str, episode: int, rollout_seed: int) -> Any:
        env = make_env(suite, task_of[task], max_episode_steps=steps, seed=rollout_seed, **settings)
        if init_states == "fixed":
            env.set_init_state_id(episode % env.num_init_states)
        return env

    def expert_for(task: str, env: Any, rollout_seed: int) -> Any:
        expert = make_expert(env)
        noise = HeldGaussianNoise(
            action_noise_std, hold_steps=action_noise_hold_steps, seed=rollout_seed
        )
        return NoisyExpert(expert, noise) if noise.active else expert

    return collect_expert_rollouts(
        opts.path,
        ExpertSource("libero", env_for, expert_for, describe),
        tasks=list(task_of),
        max_episode_steps=steps,
        **opts.rollout_arguments(),
        info={
            "suite": suite,
            "preset": preset,
            "render_size": settings["render_size"],
            "init_state": (
                "episode % num_init_states" if init_states == "fixed" else "sampled (seeded)"
            ),
            "instructions": {name: languages[t] for name, t in task_of.items()},
            "action_noise_std": action_noise_std,
            "action_noise_hold_steps": action_noise_hold_steps,
        },
    )
