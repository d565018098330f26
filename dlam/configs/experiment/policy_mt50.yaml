name: policy_mt50
kind: policy
title: "Policy transfer on MetaWorld: all four tiers (MT50)"
description: >-
  The policies of the section above, not retrained, evaluated on all 50 MT50 tasks (fewer episodes
  per task), so that every tier of the paper's Table 1 has a value. Made by
  `TRAINED=runs/results/policy SUITE=mt50 EPISODES=2 OUT=runs/results/policy_mt50
  scripts/results/policy.sh`.
source: policy_mt50
encoder_benchmark: metaworld
script: scripts/results/policy.sh
environment:
  TRAINED: "runs/results/policy"
  SUITE: "mt50"
  EPISODES: "2"
  OUT: "runs/results/policy_mt50"
