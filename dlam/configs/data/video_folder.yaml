# A folder of action-free video files (mp4, webm, gif, ...), one file per episode.
source: video_folder
path: data/video_folder
src: null                 # the folder to import (required)
resolution: 64
camera: video
fps: null                 # null: the first readable file's frame rate
crop: center              # center (square crop) | none (stretch)
heldout_fraction: 0.1
split_seed: 0
