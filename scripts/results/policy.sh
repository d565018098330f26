#!/usr/bin/env bash
# The policy rows of docs/RESULTS.md: the action-only baseline and the +DLAM / +ALAM joint policies,
# trained with the same data, steps and seed on the MetaWorld expert episodes of
# scripts/results/metaworld.sh (which must have run: its dataset and pretrained encoders are
# reused), then evaluated on the SUITE tasks with the ALAM protocol and EPISODES per task.
#
#   scripts/results/policy.sh                     # ~25 min on two cores
#   POLICIES="action_only dlam alam" STEPS=2000 TASKS=[reach,door-open] scripts/results/policy.sh
set -euo pipefail
cd "$(dirname "$0")/../.."
source scripts/results/common.sh
export MUJOCO_GL=${MUJOCO_GL:-osmesa}
pre=${PRETRAINED:-runs/results/metaworld}
data=${DATA:-$pre/data}
out=${OUT:-runs/results/policy}
steps=${STEPS:-1500}
policies=${POLICIES:-"action_only dlam"}
suite=${SUITE:-mt10}
episodes=${EPISODES:-5}
seed=${SEED:-0}
# every episode (split=null): the held-out split serves the pretraining diagnostics, policies are
# evaluated in the simulator, and it would leave some tasks without a demonstration
train=(data_path="$data" split=null trainer.steps="$steps" trainer.batch_size=32 optim.warmup_steps=100)
evaluation=(protocol=alam suite="$suite" episodes_per_task="$episodes" ${TASKS:+tasks=$TASKS})
run_info "$out" steps="$steps" seed="$seed" policies="$policies" pretrained="$pre" \
  train_policy="${train[*]}" evaluate_policy="${evaluation[*]}"
for policy in $policies; do
  dir=$out/seed$seed/$policy
  if [ "$policy" = action_only ]; then
    latent=(policy=action_only)
  else
    # labels of this encoder, computed once next to the policy runs
    labels=$out/labels/$policy
    timed "$labels" "$py" -m dlam.recipes.label checkpoint="$pre/seed$seed/$policy" \
      data_path="$data" out_path="$labels/latents" num_threads=1 progress=false
    latent=(policy=dlam policy.name="$policy" labels_path="$labels/latents")
  fi
  timed "$dir" "$py" -m dlam.recipes.train_policy "${latent[@]}" "${train[@]}" \
    trainer.seed="$seed" trainer.num_threads=1 trainer.checkpoint_every=500 \
    trainer.progress=false output_dir="$dir" resume=true
  timed "$dir/eval" "$py" -m dlam.recipes.evaluate_policy checkpoint="$dir" "${evaluation[@]}" \
    num_workers="${WORKERS:-2}" num_threads=1 progress=false num_videos=1 output_dir="$dir/eval"
done
