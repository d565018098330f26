"""dlam.data: on-disk episode datasets, collection sources, importers and samplers.

See :mod:`dlam.data.format` for the on-disk layout and :mod:`dlam.data.collect` for the
collection sources (``data.source``).
"""

from dlam.data.collect import (
    COLLECTION_SOURCES,
    LIBERO_EXPERT_SUITES,
    LIBERO_FPS,
    ROBOSUITE_FPS,
    CollectOptions,
    ExpertSource,
    collect_expert_rollouts,
    collect_lerobot,
    collect_libero,
    collect_metaworld,
    collect_robosuite,
    collect_video_folder,
    episode_seed,
    libero_task_name,
)
from dlam.data.dataset import EpisodeDataset, load_dataset
from dlam.data.format import (
    DatasetFormatError,
    EpisodeRecord,
    IncompleteDatasetError,
    incomplete_path,
)
from dlam.data.importing import ImportReport
from dlam.data.lerobot import export_lerobot, import_lerobot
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
    "COLLECTION_SOURCES",
    "CollectOptions",
    "LIBERO_EXPERT_SUITES",
    "LIBERO_FPS",
    "ROBOSUITE_FPS",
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
    "collect_lerobot",
    "collect_libero",
    "collect_metaworld",
    "collect_robosuite",
    "collect_video_folder",
    "episode_from_rollout",
    "episode_seed",
    "export_lerobot",
    "import_lerobot",
    "import_video_folder",
    "incomplete_path",
    "libero_task_name",
    "load_dataset",
    "read_video",
    "resize_frames",
    "sample_eval_windows",
]
