"""Gathering evaluation episodes' outcomes (from :func:`~dlam.eval.worker_pool.run_jobs` or an
in-process loop) into successes, crash reasons and videos: shared by the MetaWorld and LIBERO
policy evaluations."""

from __future__ import annotations

import logging
import os
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import torch
from tqdm.auto import tqdm

from dlam.eval.policy_rollout import EpisodeOutcome
from dlam.eval.worker_pool import JobFailure

__all__ = ["GatheredEpisodes", "gather_episodes", "write_video"]

logger = logging.getLogger(__name__)


def write_video(path: str | os.PathLike, frames: torch.Tensor, *, fps: int = 20) -> Path:
    """Write uint8 frames ``[T, 3, H, W]`` as an H.264 mp4 (PyAV)."""
    import av

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    array = frames.permute(0, 2, 3, 1).contiguous().numpy()
    with av.open(str(path), mode="w") as container:
        stream = container.add_stream("libx264", rate=fps)
        stream.height, stream.width = array.shape[1], array.shape[2]
        stream.pix_fmt = "yuv420p"
        for image in array:
            container.mux(stream.encode(av.VideoFrame.from_ndarray(image, format="rgb24")))
        container.mux(stream.encode())
    return path


@dataclass
class GatheredEpisodes:
    """Outcomes by job index.

    Attributes:
        successes: job index → whether the episode succeeded (a crash is a failure).
        errors: job index → ``"<description>: <reason>"`` of a crashed or hung episode.
        videos: paths of the videos written, sorted.
    """

    successes: dict[int, bool] = field(default_factory=dict)
    errors: dict[int, str] = field(default_factory=dict)
    videos: list[str] = field(default_factory=list)


def gather_episodes(
    jobs: Sequence[Any],
    outcomes: Iterable[tuple[int, EpisodeOutcome | JobFailure]],
    *,
    video_dir: str | os.PathLike,
    video_name: Callable[[Any], str],
    describe: Callable[[Any], str],
    label: Callable[[Any], str],
    progress: bool = True,
) -> GatheredEpisodes:
    """Consumes ``(job index, outcome)`` pairs as they complete.

    A :class:`~dlam.eval.worker_pool.JobFailure` (the worker crashed or hung) is a failed
    episode with its reason; an episode with frames is written as ``<video_dir>/<video_name>``
    (a video that cannot be written is logged, never fatal).

    Args:
        jobs: the jobs, indexed like the outcomes.
        outcomes: ``(index, EpisodeOutcome or JobFailure)``, every job once.

    Keyword Args:
        video_dir: where videos go.
        video_name: ``job -> file name`` of its video.
        describe: ``job -> str`` prefixing its error (e.g. ``"episode 3"``).
        label: ``job -> str`` of logs and the progress bar (e.g. the task).
        progress: show a tqdm bar.
    """
    gathered = GatheredEpisodes()
    bar = tqdm(total=len(jobs), disable=not progress, desc="evaluate", unit="episode")
    try:
        for index, outcome in outcomes:
            job = jobs[index]
            if isinstance(outcome, JobFailure):  # the worker crashed or hung
                outcome = EpisodeOutcome(False, outcome.reason, None)
            gathered.successes[index] = outcome.success
            if outcome.error is not None:
                gathered.errors[index] = f"{describe(job)}: {outcome.error}"
                logger.warning("%s %s", label(job), gathered.errors[index])
            if outcome.frames is not None:
                try:
                    path = write_video(Path(video_dir) / video_name(job), outcome.frames)
                    gathered.videos.append(str(path))
                except Exception as err:  # videos are a nicety: never lose the results
                    logger.warning("could not write the video of %s: %s", video_name(job), err)
            bar.update()
            bar.set_postfix(task=label(job))
    finally:
        bar.close()
    gathered.videos.sort()
    return gathered
