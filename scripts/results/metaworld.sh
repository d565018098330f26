#!/usr/bin/env bash
# The MetaWorld rows of docs/RESULTS.md: collect scripted-expert video of all 50 MT50 tasks
# (EPISODES per task, CAMERA (default corner2), 64 px), pretrain the six variants for STEPS steps
# each on the same data for every training seed of SEEDS (default 0), and compare them per seed
# on the same held-out windows (held-out episodes).
# Resumable: rerunning skips what is finished. TASKS=[reach,door-open] narrows the task set.
# EXTRA="model.scale_invariant_relations=true" appends pretraining overrides (recorded in run_info);
# REUSE="seed0/dlam=DIR" links that run to the identical finished run DIR (see common.sh).
# NOISE=0.5 adds Gaussian noise of that std to the experts' actions, each draw held for
# NOISE_HOLD (default 10) steps.
#
#   scripts/results/metaworld.sh                  # ~60 min on one core
#   CAMERA=gripperPOV STEPS=1500 OUT=runs/results/metaworld_gripper \
#       scripts/results/metaworld.sh              # the wrist-camera probe
#
# Then: python -m dlam.recipes.results (regenerates docs/RESULTS.md).
set -euo pipefail
cd "$(dirname "$0")/../.."
source scripts/results/common.sh
export MUJOCO_GL=${MUJOCO_GL:-osmesa}
out=${OUT:-runs/results/metaworld}
data=${DATA:-$out/data}
steps=${STEPS:-800}
episodes=${EPISODES:-2}
seeds=${SEEDS:-0}
camera=${CAMERA:-corner2}
collect=(data.path="$data" data.episodes_per_task="$episodes" data.max_episode_steps=150
  "data.cameras=[$camera]" data.heldout_fraction=0.1 ${TASKS:+data.tasks=$TASKS}
  ${NOISE:+data.action_noise_std=$NOISE data.action_noise_hold_steps=${NOISE_HOLD:-10}})
train=(data=metaworld data.path="$data" sampler.gaps=10 model_size.fusion=early
  trainer.steps="$steps" trainer.batch_size=16 optim.lr=1e-3 optim.warmup_steps=40 ${EXTRA:-})
evaluation=(data_path="$data" camera="$camera" gap=10 num_windows=128 precision=auto)
run_info "$out" steps="$steps" seeds="$seeds" variants="$VARIANTS" collect="${collect[*]}" \
  pretrain="${train[*]}" evaluate="${evaluation[*]}" ${REUSE:+"reuse=$REUSE"}
timed "$out/collect" "$py" -m dlam.recipes.collect "${collect[@]}" progress=false
for seed in $seeds; do
  pretrain_and_compare
done
