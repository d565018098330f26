"""The ``metaworld`` collection source: MetaWorld MT50 scripted-expert rollouts."""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from dlam.data.collect.base import COLLECTION_SOURCES, CollectOptions
from dlam.data.collect.expert_rollouts import ExpertSource, collect_expert_rollouts

__all__ = ["METAWORLD_DEFAULTS", "collect_metaworld"]

#: The defaults of the shared options: two views, 200 steps, 80 Hz (frame_skip 5 x 2.5 ms).
METAWORLD_DEFAULTS: dict[str, Any] = {
    "cameras": ("corner2", "gripperPOV"),
    "max_episode_steps": 200,
    "fps": 80.0,
}


@COLLECTION_SOURCES.register("metaworld")
def collect_metaworld(
    path: str | Path,
    *,
    tasks: Sequence[str] | None = None,
    action_noise_std: float = 0.0,
    action_noise_hold_steps: int = 1,
    terminate_on_success: bool = False,
    env_preset: str = "default",
    make_env: Callable[..., Any] | None = None,
    make_policy: Callable[..., Any] | None = None,
    **options: Any,
) -> Path:
    """Rolls the MetaWorld scripted experts and writes every episode into a dataset.

    Each episode runs in a fresh env seeded by :func:`~dlam.data.episode_seed`; an interrupted
    run resumes after its last complete episode (:func:`dlam.data.collect_expert_rollouts`).

    Args:
        path (str or Path): dataset directory to write.

    Keyword Args:
        tasks (sequence of str, optional): MetaWorld v3 task names; all MT50 tasks by default.
        action_noise_std (float, optional): Gaussian noise on the expert's actions.
        action_noise_hold_steps (int, optional): steps each noise draw is held for (1: white
            noise; see :class:`dlam.envs.MetaWorldExpertPolicy`).
        terminate_on_success (bool, optional): end an episode at its first success.
        env_preset (str, optional): the :data:`dlam.envs.METAWORLD_PRESETS` entry whose render
            settings (:data:`~dlam.envs.metaworld.METAWORLD_RENDER_ARGS`: the ``alam``
            preset's moved corner2) the envs are built with, so that the data match an
            evaluation under that protocol; the cameras, resolution, steps and seeds stay
            these options'. Recorded in ``metadata["render"]["preset"]``. Defaults to
            ``"default"`` (MuJoCo's camera poses).
        make_env (callable, optional): env factory with the signature of
            ``dlam.envs.make_metaworld_env`` (default: that one; a custom factory records
            no ``metadata["render"]``).
        make_policy (callable, optional): policy factory with the signature of
            ``dlam.envs.MetaWorldExpertPolicy`` (default: that one).
        **options: the shared :class:`~dlam.data.CollectOptions` (``episodes_per_task``,
            ``cameras``, ``resolution``, ``max_episode_steps``, ``seed``, ``fps``,
            ``heldout_fraction``, ``split_seed``, ``resume``, ``overwrite``, ``progress``);
            unset ones from :data:`METAWORLD_DEFAULTS`.

    Returns:
        The dataset path; its ``metadata["render"]`` is
        :func:`~dlam.envs.metaworld.describe_metaworld_render` of the envs.

    Raises:
        ValueError: on an unknown task or preset (the message lists the valid ones).
    """
    from dlam.envs.metaworld import describe_metaworld_render, metaworld_render_settings

    render_settings = metaworld_render_settings(env_preset)
    opts = CollectOptions.create(path, METAWORLD_DEFAULTS, options)
    if opts.finished():
        return opts.path
    describe = None
    if make_env is None:
        describe = functools.partial(describe_metaworld_render, preset=env_preset)
    if make_env is None or make_policy is None or tasks is None:
        from dlam.envs import MT50_TASKS, MetaWorldExpertPolicy, make_metaworld_env

        make_env, make_policy = make_env or make_metaworld_env, make_policy or MetaWorldExpertPolicy
        unknown = [t for t in tasks or () if t not in MT50_TASKS]
        if unknown:
            raise ValueError(f"Unknown MetaWorld tasks {unknown}; valid tasks: {list(MT50_TASKS)}.")
        tasks = list(MT50_TASKS) if tasks is None else list(tasks)

    def env_for(task: str, episode: int, rollout_seed: int) -> Any:
        return make_env(
            task,
            cameras=tuple(opts.cameras),
            resolution=opts.resolution,
            max_episode_steps=opts.max_episode_steps,
            seed=rollout_seed,
            terminate_on_success=terminate_on_success,
            **render_settings,
        )

    def policy_for(task: str, env: Any, rollout_seed: int) -> Any:
        return make_policy(
            task,
            noise_std=action_noise_std,
            noise_hold_steps=action_noise_hold_steps,
            seed=rollout_seed,
        )

    return collect_expert_rollouts(
        opts.path,
        ExpertSource("metaworld", env_for, policy_for, describe),
        tasks=tasks,
        max_episode_steps=opts.max_episode_steps,
        **opts.rollout_arguments(),
        info={
            "action_noise_std": action_noise_std,
            "action_noise_hold_steps": action_noise_hold_steps,
            "terminate_on_success": terminate_on_success,
            "env_preset": env_preset,
        },
    )
