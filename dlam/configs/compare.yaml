# Evaluate several checkpoints on the SAME windows and write comparison tables.
#   python -m dlam.recipes.compare checkpoints=[runs/pretrain/alam-seed0,runs/pretrain/dlam-seed0] \
#       names=[ALAM,DLAM] data_path=data/mt50 output_dir=eval/compare
# Window, network and measurement settings are those of evaluate.yaml.
defaults:
  - evaluate
  - _self_

checkpoint: null
checkpoints: ???         # list of checkpoints (or "untrained:<variant>" entries)
names: null              # one label per checkpoint; defaults to their folder names
output_dir: outputs/compare
per_model_reports: true  # also write <output_dir>/<name>/{metrics.json,report.md,*.png}
