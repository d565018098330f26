"""dlam.data: on-disk episode datasets, importers and samplers.

See :mod:`dlam.data.format` for the on-disk layout.
"""

from dlam.data.collection import ExpertSource, collect_expert_rollouts, episode_seed
from dlam.data.dataset import EpisodeDataset, load_dataset
from dlam.data.format import (
    DatasetFormatError,
    EpisodeRecord,
    IncompleteDatasetError,
    incomplete_path,
)
from dlam.data.importing import ImportReport
from dlam.data.lerobot import import_lerobot
from dlam.data.rollouts import episode_from_rollout
from dlam.data.samplers import (
    VIEW_KEY,
    EqualGapSampler,
    TripletFrames,
    TripletSampler,
    benchmark_sampling,
    make_triplet_buffer,
    sample_eval_windows,
)
from dlam.data.splits import assign_splits
from dlam.data.video import VideoDecodeError, read_video, resize_frames
from dlam.data.video_folder import import_video_folder
from dlam.data.writer import EpisodeDatasetWriter

__all__ = [
    "VIEW_KEY",
    "EqualGapSampler",
    "TripletFrames",
    "make_triplet_buffer",
    "DatasetFormatError",
    "EpisodeDataset",
    "EpisodeDatasetWriter",
    "EpisodeRecord",
    "ExpertSource",
    "ImportReport",
    "IncompleteDatasetError",
    "TripletSampler",
    "VideoDecodeError",
    "assign_splits",
    "benchmark_sampling",
    "collect_expert_rollouts",
    "episode_from_rollout",
    "episode_seed",
    "import_lerobot",
    "import_video_folder",
    "incomplete_path",
    "load_dataset",
    "read_video",
    "resize_frames",
    "sample_eval_windows",
]
