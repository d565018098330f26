"""The ``robosuite`` collection source: Lift, Stack and PickPlaceCan scripted-expert rollouts."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from dlam.data.collect.base import COLLECTION_SOURCES, CollectOptions
from dlam.data.collect.expert_rollouts import ExpertSource, collect_expert_rollouts

__all__ = ["ROBOSUITE_DEFAULTS", "ROBOSUITE_FPS", "collect_robosuite"]

#: Frame rate of robosuite rollouts: one frame per control step at robosuite's default 20 Hz.
ROBOSUITE_FPS = 20.0
#: The defaults of the shared options: agentview and the wrist camera, 20 Hz; the step limit
#: ``None`` is per task (``EXPERT_EPISODE_STEPS``).
ROBOSUITE_DEFAULTS: dict[str, Any] = {
    "cameras": ("agentview", "robot0_eye_in_hand"),
    "fps": ROBOSUITE_FPS,
}


@COLLECTION_SOURCES.register("robosuite")
def collect_robosuite(
    path: str | Path,
    *,
    tasks: Sequence[str] | None = None,
    terminate_on_success: bool = True,
    make_env: Callable[..., Any] | None = None,
    make_expert: Callable[..., Any] | None = None,
    **options: Any,
) -> Path:
    """Rolls the robosuite scripted experts (Lift, Stack, PickPlaceCan) into a dataset.

    The same loop and layout as :func:`~dlam.data.collect_metaworld`: episode ``e`` of ``task``
    runs in a fresh :class:`~dlam.envs.RobosuiteTaskEnv` (fast render settings: no shadows, no
    reflections) seeded with ``episode_seed(seed, task, e)`` (robosuite's object placements),
    driven by the task's expert (:func:`dlam.envs.robosuite_expert_success.make_expert`).
    robosuite tasks have no language: each episode stores its task's fixed instruction,
    :data:`dlam.envs.ROBOSUITE_INSTRUCTIONS` (``"lift the red cube"``, ``"stack the red cube
    on the green cube"``, ``"pick up the can and place it in its bin"``). Stored per frame:
    both cameras uint8 ``[T, 3, H, W]``, ``action`` float32 ``[T, 7]`` (OSC delta pose +
    gripper), ``("observation", "state")`` float32 ``[T, 8]``.

    Args:
        path (str or Path): dataset directory to write.

    Keyword Args:
        tasks (sequence of str, optional): tasks with an expert; all three by default.
        terminate_on_success (bool, optional): end an episode at its first success (as
            LIBERO episodes do); otherwise the rest of the step limit is mostly the expert
            hovering. Defaults to ``True``.
        make_env (callable, optional): env factory with the signature of
            ``dlam.envs.make_robosuite_env`` (default: that one).
        make_expert (callable, optional): ``make_expert(task, env) -> policy`` (default:
            :func:`dlam.envs.robosuite_expert_success.make_expert`).
        **options: the shared :class:`~dlam.data.CollectOptions`; unset ones from
            :data:`ROBOSUITE_DEFAULTS`. Cameras come from :data:`dlam.envs.ROBOSUITE_CAMERAS`;
            ``max_episode_steps=None`` is per task,
            :data:`~dlam.envs.robosuite_expert_success.EXPERT_EPISODE_STEPS` (150 / 250 / 300,
            2-3 times the experts' mean steps to success).

    Returns:
        The dataset path; with the default ``make_env`` its ``metadata["render"]`` is
        :func:`~dlam.envs.robosuite.describe_robosuite_render` of the envs.

    Raises:
        ValueError: on a task without an expert (the message lists the valid ones).
        ImportError: without the ``libero`` extra (robosuite), with the install command.
    """
    opts = CollectOptions.create(path, ROBOSUITE_DEFAULTS, options)
    if opts.finished():
        return opts.path
    # imported here: running ``python -m dlam.envs.robosuite_expert_success`` must find it
    # absent from sys.modules
    from dlam.envs import make_robosuite_env
    from dlam.envs.robosuite import describe_robosuite_render
    from dlam.envs.robosuite_expert_success import EXPERT_EPISODE_STEPS
    from dlam.envs.robosuite_expert_success import make_expert as default_expert

    describe = describe_robosuite_render if make_env is None else None
    make_env, make_expert = make_env or make_robosuite_env, make_expert or default_expert
    unknown = [t for t in tasks or () if t not in EXPERT_EPISODE_STEPS]
    if unknown:
        raise ValueError(
            f"No robosuite expert for tasks {unknown}; tasks with an expert: "
            f"{list(EXPERT_EPISODE_STEPS)}."
        )
    tasks = list(EXPERT_EPISODE_STEPS) if tasks is None else list(tasks)
    steps = (
        {t: EXPERT_EPISODE_STEPS[t] for t in tasks}
        if opts.max_episode_steps is None
        else dict.fromkeys(tasks, int(opts.max_episode_steps))
    )

    def env_for(task: str, episode: int, rollout_seed: int) -> Any:
        return make_env(
            task,
            cameras=tuple(opts.cameras),
            resolution=opts.resolution,
            max_episode_steps=steps[task],
            terminate_on_success=terminate_on_success,
            seed=rollout_seed,
        )

    def expert_for(task: str, env: Any, rollout_seed: int) -> Any:
        return make_expert(task, env)

    return collect_expert_rollouts(
        opts.path,
        ExpertSource("robosuite", env_for, expert_for, describe),
        tasks=tasks,
        max_episode_steps=steps,
        **opts.rollout_arguments(),
        info={"terminate_on_success": terminate_on_success},
    )
