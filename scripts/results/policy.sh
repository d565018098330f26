#!/usr/bin/env bash
# The policy rows of docs/RESULTS.md: the action-only baseline and the +DLAM / +ALAM joint policies,
# trained with the same data, steps and seed on the MetaWorld expert episodes of
# scripts/results/metaworld.sh (which must have run: its dataset and pretrained encoders are
# reused), then evaluated on the SUITE tasks with the ALAM protocol and EPISODES per task.
#
#   scripts/results/policy.sh                     # ~25 min on two cores
#   POLICIES="action_only dlam alam" STEPS=2000 TASKS=[reach,door-open] scripts/results/policy.sh
#   TRAINED=runs/results/policy SUITE=mt50 EPISODES=2 OUT=runs/results/policy_mt50 \
#       scripts/results/policy.sh                 # those policies on all four tiers (no training)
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
policy_train=(data_path="$data" split=null trainer.steps="$steps" trainer.batch_size=32
  optim.warmup_steps=100)
policy_evaluation=(protocol=alam suite="$suite" episodes_per_task="$episodes" ${TASKS:+tasks=$TASKS})
trained_root=${TRAINED:-$out}
run_info "$out" steps="$steps" seed="$seed" policies="$policies" pretrained="$pre" \
  trained="$trained_root" train_policy="${policy_train[*]}" \
  evaluate_policy="${policy_evaluation[*]}"
train_and_evaluate_policies
