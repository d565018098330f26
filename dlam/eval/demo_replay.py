"""Open-loop replay of a collected MetaWorld dataset's actions through the env that collected
them: a check that the data and the simulator agree.

Every episode of a dataset written by :func:`dlam.data.collect_metaworld` was rolled in a fresh
env seeded with ``episode_seed(seed, task, e)`` (:func:`dlam.data.episode_seed`; ``seed`` is the
dataset's ``metadata["info"]["seed"]``, ``e`` the index in its source id
``metaworld/<task>/<e>``). :func:`replay_demonstrations` rebuilds that env (same task, seed,
cameras, resolution, step limit and ``terminate_on_success``), resets it, executes the recorded
actions one by one and compares what it observes before each action with the recorded frame:
the state ``[S]`` (hand xyz and gripper) and the images. MetaWorld is deterministic given its
seed, so on a faithful dataset every error is 0 and the replay succeeds exactly when the
recording did; a non-zero error names the first step where they part.

The stored state holds the hand only, and an open-loop hand moves the same whatever the object
and goal placements (until it touches something): an env built with another seed replays the
recorded states exactly. What sees the placements is the images (the objects, where they are
rendered) and the success and episode length (the goal), hence the images are compared by
default (``--no-images`` skips the rendering) and an episode agrees only with the same success
and no early end.

With ``preset`` (``--preset alam``) the replay runs in the env of an evaluation protocol
(:data:`dlam.envs.METAWORLD_PRESETS`) instead: the preset's settings (e.g. the ALAM protocol's
moved corner2 camera) with the collection's task, seed, cameras, resolution, step limit and
``terminate_on_success``, which shows whether the policy meets, at evaluation, the observations
it was trained on.

Examples::

    python -m dlam.eval.demo_replay data/mw
    python -m dlam.eval.demo_replay data/mw --episodes 0 3 --json replay.json
    python -m dlam.eval.demo_replay data/mw --preset alam
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from tensordict import TensorDictBase
from torchrl.envs.utils import step_mdp

from dlam.data import EpisodeDataset, episode_seed
from dlam.keys import ACTION_KEY, STATE_KEY, SUCCESS_KEY, image_key

__all__ = ["ReplayResult", "main", "replay_demonstrations", "replay_episode"]

#: ``make_env(task, **kwargs) -> env``: the signature of :func:`dlam.envs.make_metaworld_env`.
EnvFactory = Callable[..., Any]

#: The collection source a replayable dataset names in ``metadata["info"]["source"]``.
SOURCE = "metaworld"


@dataclass(frozen=True)
class ReplayResult:
    """One episode's replay against its recording.

    Attributes:
        episode: the dataset's episode id.
        task: its task.
        seed: the env seed the replay used (the collection's, :func:`dlam.data.episode_seed`).
        steps: recorded actions executed.
        recorded_success: the dataset's success flag (``None``: not recorded).
        replayed_success: the replay succeeded at some step.
        max_state_error: largest |replayed − recorded| state over steps and dims.
        max_image_error: largest |replayed − recorded| pixel (uint8 levels, 0–255) over steps,
            cameras and pixels; ``None`` when images were not compared.
        image_errors: the same per camera (``None`` when images were not compared).
        first_divergent_step: the first step whose state (or compared image) differs by more
            than the tolerance (``None``: none did).
        ended_early: the env reported done before the recorded actions ran out.
    """

    episode: int
    task: str
    seed: int
    steps: int
    recorded_success: bool | None
    replayed_success: bool
    max_state_error: float
    max_image_error: float | None
    image_errors: dict[str, float] | None
    first_divergent_step: int | None
    ended_early: bool

    @property
    def agrees(self) -> bool:
        """No divergent step, no early end, and the same success (where one was recorded)."""
        same_success = self.recorded_success is None or (
            self.recorded_success == self.replayed_success
        )
        return self.first_divergent_step is None and not self.ended_early and same_success


def _source_episode(dataset: EpisodeDataset, episode: int) -> tuple[str, int]:
    """``(task, index of the episode within its task)`` from the source id
    ``metaworld/<task>/<e>``."""
    record = dataset.episodes[episode]
    parts = (record.source or "").split("/")
    if len(parts) != 3 or parts[0] != SOURCE or not parts[2].isdigit():
        raise ValueError(
            f"{dataset.path}: episode {episode} has source {record.source!r}; expected "
            f"'{SOURCE}/<task>/<episode index>' (a dataset written by dlam.data.collect_metaworld)"
        )
    return parts[1], int(parts[2])


def _check_source(dataset: EpisodeDataset) -> dict[str, Any]:
    info = dict(dataset.metadata.get("info") or {})
    if info.get("source") != SOURCE:
        raise ValueError(
            f"{dataset.path} was collected by source {info.get('source')!r}; only "
            f"{SOURCE!r} datasets (dlam.data.collect_metaworld) can be replayed"
        )
    if not dataset.has_actions or dataset.states is None:
        raise ValueError(f"{dataset.path} stores no actions or no states: nothing to replay")
    return info


def replay_episode(
    dataset: EpisodeDataset,
    episode: int,
    *,
    compare_images: bool = True,
    tolerance: float = 1e-5,
    preset: str | None = None,
    make_env: EnvFactory | None = None,
) -> ReplayResult:
    """Replays one episode of ``dataset`` open-loop (see the module docstring).

    Args:
        dataset: a MetaWorld dataset (:func:`dlam.data.collect_metaworld`).
        episode: its episode id.

    Keyword Args:
        compare_images: render the dataset's cameras and compare the frames too (the state
            alone cannot tell the object and goal placements; see the module docstring).
        tolerance: a step whose state error exceeds it (or whose image error exceeds
            ``255 * tolerance`` levels, at least 1) is divergent.
        preset: replay in this evaluation preset's env (see the module docstring; ``None``:
            the collection's env, with the render settings of its ``data.env_preset``).
        make_env: the env factory with the signature of :func:`dlam.envs.make_metaworld_env`
            (default: that one, which the collection used, with ``preset``'s settings when
            given).

    Raises:
        ValueError: a dataset not collected from MetaWorld, without actions or states, an
            episode whose source id is not ``metaworld/<task>/<e>``, or an unknown preset.
    """
    info = _check_source(dataset)
    if make_env is None:
        from dlam.envs import make_metaworld_env as make_env
    if preset is not None:
        from dlam.envs import METAWORLD_PRESETS

        settings: dict[str, Any] = dict(METAWORLD_PRESETS[preset])
    else:
        # the collection's env: the render settings of the preset it was collected under
        from dlam.envs.metaworld import metaworld_render_settings

        settings = metaworld_render_settings(str(info.get("env_preset", "default")))
    task, index = _source_episode(dataset, episode)
    seed = episode_seed(int(info.get("seed", 0)), task, index)
    limit = info.get("max_episode_steps", 200)
    limit = int(limit[task] if isinstance(limit, dict) else limit)
    frames = dataset.episode(episode)
    cameras = list(dataset.cameras)
    env = make_env(
        task,
        **{
            **settings,
            "cameras": tuple(cameras),
            "resolution": dataset.resolution[0],
            "max_episode_steps": limit,
            "seed": seed,
            "terminate_on_success": bool(info.get("terminate_on_success", False)),
            "render": compare_images,
        },
    )
    image_tolerance = max(1.0, 255.0 * tolerance)
    state_error, divergent = 0.0, None
    image_errors = dict.fromkeys(cameras, 0.0)
    success, ended_early, steps = False, False, 0
    try:
        td: TensorDictBase = env.reset()
        for t in range(frames.shape[0]):
            step_state = (td.get(STATE_KEY).float() - frames.get(STATE_KEY)[t].float()).abs()
            state_error = max(state_error, float(step_state.max()))
            over = float(step_state.max()) > tolerance
            if compare_images:
                for camera in cameras:
                    diff = td.get(image_key(camera)).int() - frames.get(image_key(camera))[t].int()
                    step_image = float(diff.abs().max())
                    image_errors[camera] = max(image_errors[camera], step_image)
                    over = over or step_image > image_tolerance
            if over and divergent is None:
                divergent = t
            td.set(ACTION_KEY, frames.get(ACTION_KEY)[t].clone())
            td = env.step(td)
            steps += 1
            success = success or bool(td.get(("next", SUCCESS_KEY)).any())
            if bool(td.get(("next", "done")).any()) and t + 1 < frames.shape[0]:
                ended_early = True
                break
            td = step_mdp(td)
    finally:
        env.close()
    return ReplayResult(
        episode=int(episode),
        task=task,
        seed=seed,
        steps=steps,
        recorded_success=dataset.episodes[episode].success,
        replayed_success=success,
        max_state_error=state_error,
        max_image_error=max(image_errors.values()) if compare_images else None,
        image_errors=image_errors if compare_images else None,
        first_divergent_step=divergent,
        ended_early=ended_early,
    )


def replay_demonstrations(
    path: str | os.PathLike | EpisodeDataset,
    *,
    episodes: Sequence[int] | None = None,
    compare_images: bool = True,
    tolerance: float = 1e-5,
    preset: str | None = None,
    make_env: EnvFactory | None = None,
) -> list[ReplayResult]:
    """:func:`replay_episode` for every episode (or ``episodes``) of a MetaWorld dataset.

    Args:
        path: the dataset directory (or the loaded dataset).

    Keyword Args:
        episodes: episode ids (``None``: all).
        compare_images, tolerance, preset, make_env: as :func:`replay_episode`.

    Returns:
        One :class:`ReplayResult` per episode, in ``episodes`` order.
    """
    dataset = path if isinstance(path, EpisodeDataset) else EpisodeDataset.load(path)
    _check_source(dataset)
    ids = range(dataset.num_episodes) if episodes is None else episodes
    return [
        replay_episode(
            dataset,
            e,
            compare_images=compare_images,
            tolerance=tolerance,
            preset=preset,
            make_env=make_env,
        )
        for e in ids
    ]


def _format(results: Sequence[ReplayResult]) -> str:
    def fmt(value: float | None) -> str:
        return "-" if value is None or math.isnan(value) else f"{value:.3g}"

    lines = [
        "| episode | task | seed | steps | recorded success | replayed success "
        "| max state error | max image error per camera | first divergent step | agrees |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in results:
        images = (
            "-"
            if r.image_errors is None
            else ", ".join(f"{c} {fmt(e)}" for c, e in r.image_errors.items())
        )
        divergent = "-" if r.first_divergent_step is None else str(r.first_divergent_step)
        steps = f"{r.steps} (ended early)" if r.ended_early else str(r.steps)
        lines.append(
            f"| {r.episode} | {r.task} | {r.seed} | {steps} | {r.recorded_success} "
            f"| {r.replayed_success} | {fmt(r.max_state_error)} | {images} "
            f"| {divergent} | {'yes' if r.agrees else 'no'} |"
        )
    agree = sum(r.agrees for r in results)
    lines.append(f"\n{agree} of {len(results)} episodes agree with their recording.")
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    """The command line (see the module docstring); exit status 1 when an episode disagrees."""
    parser = argparse.ArgumentParser(
        prog="python -m dlam.eval.demo_replay",
        description="Replay a MetaWorld dataset's actions open-loop through its collection env.",
    )
    parser.add_argument("data_path", type=Path, help="the dataset directory")
    parser.add_argument("--episodes", type=int, nargs="*", help="episode ids (default: all)")
    parser.add_argument(
        "--no-images", action="store_true", help="compare the states only (no rendering)"
    )
    parser.add_argument("--tolerance", type=float, default=1e-5, help="state error tolerance")
    parser.add_argument(
        "--preset", help="replay in this evaluation preset's env (default: the collection's)"
    )
    parser.add_argument("--json", type=Path, help="also write the results as JSON here")
    args = parser.parse_args(argv)
    results = replay_demonstrations(
        args.data_path,
        episodes=args.episodes,
        compare_images=not args.no_images,
        tolerance=args.tolerance,
        preset=args.preset,
    )
    print(_format(results))
    if args.json is not None:
        rows = [{**asdict(r), "agrees": r.agrees} for r in results]
        args.json.write_text(json.dumps(rows, indent=2) + "\n")
    return 0 if all(r.agrees for r in results) else 1


if __name__ == "__main__":
    sys.exit(main())
