#!/usr/bin/env bash
# LIBERO rows for docs/RESULTS.md: collect scripted-expert video of all 10 tasks of SUITE (default
# libero_object; libero_spatial is the other suite with an expert), EPISODES per task (episode e
# starts from init state e), CAMERA (default agentview), 64 px, then pretrain the variants for
# STEPS steps each on the same data with one seed and compare them on the same held-out windows
# (held-out episodes). Needs the libero extra (make libero).
# Resumable: rerunning skips what is finished. TASK_IDS=[0,1] narrows the task set.
# EXTRA="model.scale_invariant_relations=true" appends pretraining overrides (recorded in run_info).
# GAP (default 10) is the frame gap of pretraining and of the comparison. COLLECT_ONLY=1 stops after
# the collection.
#
#   scripts/results/libero.sh                     # collection ~20 min on 2 busy cores
#   SUITE=libero_spatial OUT=runs/results/libero_spatial scripts/results/libero.sh
#   DATA=/elsewhere/libero_object scripts/results/libero.sh   # reuse collected data
#
# Then: python -m dlam.recipes.results (regenerates docs/RESULTS.md).
set -euo pipefail
cd "$(dirname "$0")/../.."
source scripts/results/common.sh
export MUJOCO_GL=${MUJOCO_GL:-osmesa}
suite=${SUITE:-libero_object}
out=${OUT:-runs/results/libero}
data=${DATA:-$out/data}
steps=${STEPS:-800}
episodes=${EPISODES:-3}
seed=${SEED:-0}
camera=${CAMERA:-agentview}
gap=${GAP:-10}
collect=(data=libero data.path="$data" data.suite="$suite" data.episodes_per_task="$episodes"
  "data.cameras=[$camera]" data.resolution=64 data.heldout_fraction=0.1
  ${TASK_IDS:+data.task_ids=$TASK_IDS})
train=(data=libero data.path="$data" sampler.gaps="$gap" model_size.fusion=early
  trainer.steps="$steps" trainer.batch_size=16 optim.lr=1e-3 optim.warmup_steps=40 ${EXTRA:-})
evaluation=(data_path="$data" camera="$camera" gap="$gap" num_windows=128 precision=auto)
run_info "$out" suite="$suite" steps="$steps" seed="$seed" variants="$VARIANTS" \
  collect="${collect[*]}" pretrain="${train[*]}" evaluate="${evaluation[*]}"
timed "$out/collect" "$py" -m dlam.recipes.collect "${collect[@]}" progress=false
[ -n "${COLLECT_ONLY:-}" ] && exit 0
pretrain_and_compare
