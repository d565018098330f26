#!/usr/bin/env bash
# The synthetic-benchmark rows of docs/RESULTS.md: the six variants x SEEDS on panning video
# (make_translation_video: a camera panning over a texture by a known displacement per frame),
# each pretrained for STEPS steps, then one compare per seed on the same held-out windows of
# another video seed. Resumable: rerunning skips finished runs and continues a killed one.
#
#   scripts/results/synthetic.sh                  # ~90 min on one core (18 runs + 3 compares)
#   SEEDS="0" STEPS=600 scripts/results/synthetic.sh
#   EXTRA="model.scale_invariant_relations=true" OUT=... scripts/results/synthetic.sh  # a departure
#
# Then: python -m dlam.recipes.results (regenerates docs/RESULTS.md from the comparison.json).
set -euo pipefail
cd "$(dirname "$0")/../.."
source scripts/results/common.sh
out=${OUT:-runs/results/synthetic}
seeds=${SEEDS:-"0 1 2"}
steps=${STEPS:-600}
# The protocol: early fusion (issue 7: the late-fusion encoder never used its latent here).
synthetic_protocol "$steps" early
train=("${synthetic_train[@]}" ${EXTRA:-})
evaluation=("${synthetic_evaluation[@]}")
run_info "$out" steps="$steps" seeds="$seeds" variants="$VARIANTS" \
  pretrain="${train[*]}" evaluate="${evaluation[*]}"
for seed in $seeds; do
  ckpts=()
  for variant in $VARIANTS; do
    dir=$out/seed$seed/$variant
    pretrain_run "$dir" "$variant" trainer.checkpoint_every=200
    ckpts+=("$dir")
  done
  list=$(IFS=,; echo "${ckpts[*]}")
  names=$(echo "$VARIANTS" | tr ' ' ',')
  plots=false; [ "$seed" = "${seeds%% *}" ] && plots=true
  timed "$out/seed$seed/compare" "$py" -m dlam.recipes.compare checkpoints="[$list]" \
    names="[$names]" "${evaluation[@]}" plots="$plots" per_model_reports="$plots" \
    out_dir="$out/seed$seed/compare"
done
