#!/usr/bin/env bash
# The protocol ablation of docs/RESULTS.md: dlam_no_relations and dlam with the paper-style late
# fusion, trained exactly like seed 0 of scripts/results/synthetic.sh (which must have run; its
# early-fusion runs are reused), then all four compared on the same held-out windows.
#
#   scripts/results/protocol.sh                   # ~12 min on one core
set -euo pipefail
cd "$(dirname "$0")/../.."
source scripts/results/common.sh
out=${OUT:-runs/results/protocol}
early=${EARLY:-runs/results/synthetic}/seed0
steps=${STEPS:-600}
synthetic_protocol "$steps" late
train=("${synthetic_train[@]}")
evaluation=("${synthetic_evaluation[@]}")
for variant in dlam_no_relations dlam; do
  [ -e "$early/$variant/done" ] || { echo "run scripts/results/synthetic.sh first ($early/$variant)"; exit 1; }
done
run_info "$out" steps="$steps" pretrain="${train[*]}" evaluate="${evaluation[*]}" \
  early_fusion_runs="$early"
seed=0
for variant in dlam_no_relations dlam; do
  pretrain_run "$out/seed0/${variant}_late" "$variant" trainer.checkpoint_every=200
done
timed "$out/seed0/compare" "$py" -m dlam.recipes.compare \
  checkpoints="[$early/dlam_no_relations,$out/seed0/dlam_no_relations_late,$early/dlam,$out/seed0/dlam_late]" \
  names="[dlam_no_relations_early,dlam_no_relations_late,dlam_early,dlam_late]" \
  "${evaluation[@]}" plots=false per_model_reports=false out_dir="$out/seed0/compare"
