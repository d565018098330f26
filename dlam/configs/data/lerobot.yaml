# A local LeRobot-format dataset (v2.x or v3.x layout; parquet needs pyarrow), e.g. one written by
# python -m dlam.data.lerobot export (whose dlam episode records import back).
source: lerobot
path: data/lerobot
src: null                 # the LeRobot dataset root, holding meta/info.json (required)
resolution: 64
video_keys: null          # null: every video feature
crop: center              # center (square crop) | none (stretch)
with_actions: null        # null: import actions/states when pyarrow is installed
heldout_fraction: 0.1
split_seed: 0
