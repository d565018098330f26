#!/usr/bin/env bash
# The LIBERO policy rows of docs/RESULTS.md, all in one folder:
# 1. demonstrations: the pick-and-place expert on every task of SUITE (default libero_object),
#    EPISODES per task, each from a placement LIBERO samples with the episode's seed
#    (data.init_states=sampled), so that the 50 fixed init states of the evaluation stay unseen;
#    agent view at 64 px, rendered as the openpi evaluation renders (256 px, shadows and
#    reflections on) so that training and evaluation frames look alike;
# 2. pretraining: VARIANTS (default "lam dlam") on that video, compared on its held-out windows;
# 3. policies: POLICIES (action_only and every variant's +latent policy), the same data, STEPS
#    and seed, into $OUT/policies, evaluated on SUITE with the openpi protocol and TRIALS per
#    task (reduced: 3, from init states 0-2). Needs the libero extra (make libero).
# Resumable: rerunning skips what is finished. TASK_IDS=[0,1] narrows the task set (collection
# and evaluation); COLLECT_ONLY=1 stops after the collection.
#
#   scripts/results/libero_policy.sh            # ~2 h on two cores
#   EPISODES=3 POLICIES=action_only TRIALS=1 OUT=/tmp/lp scripts/results/libero_policy.sh
#
# Then: python -m dlam.recipes.results (regenerates docs/RESULTS.md).
set -euo pipefail
cd "$(dirname "$0")/../.."
VARIANTS=${VARIANTS:-"lam dlam"}  # before common.sh, which defaults to all six
source scripts/results/common.sh
export MUJOCO_GL=${MUJOCO_GL:-osmesa}
suite=${SUITE:-libero_object}
out=${OUT:-runs/results/libero_policy}
data=$out/data
pre=$out
policy_out=$out/policies
episodes=${EPISODES:-10}
pretrain_steps=${PRETRAIN_STEPS:-800}
steps=${STEPS:-3000}
policies=${POLICIES:-"action_only $VARIANTS"}
trials=${TRIALS:-reduced}
seed=${SEED:-0}
collect=(data=libero data.path="$data" data.suite="$suite" data.episodes_per_task="$episodes"
  data.init_states=sampled data.preset=openpi data.render_size=256 "data.cameras=[agentview]"
  data.resolution=64 data.heldout_fraction=0.1 ${TASK_IDS:+data.task_ids=$TASK_IDS})
train=(data=libero data.path="$data" sampler.gaps=10 model_size.fusion=early
  trainer.steps="$pretrain_steps" trainer.batch_size=16 optim.lr=1e-3 optim.warmup_steps=40)
evaluation=(data_path="$data" camera=agentview gap=10 num_windows=128 precision=auto)
policy_train=(data_path="$data" split=null trainer.steps="$steps" trainer.batch_size=32
  optim.warmup_steps=100)
policy_evaluation=(benchmark=libero protocol=openpi "suites=[$suite]" trials="$trials"
  ${TASK_IDS:+task_ids=$TASK_IDS})
run_info "$out" suite="$suite" seed="$seed" variants="$VARIANTS" policies="$policies" \
  collect="${collect[*]}" pretrain="${train[*]}" evaluate="${evaluation[*]}" \
  train_policy="${policy_train[*]}" evaluate_policy="${policy_evaluation[*]}"
mkdir -p "$policy_out" && cp "$out/run_info.json" "$policy_out/run_info.json"
timed "$out/collect" "$py" -m dlam.recipes.collect "${collect[@]}" progress=false
[ -n "${COLLECT_ONLY:-}" ] && exit 0
pretrain_and_compare
train_and_evaluate_policies
