name: policy
kind: policy
title: "Policy transfer on MetaWorld"
description: >-
  Flow-matching policies trained on the expert episodes of the MetaWorld benchmark above (same data,
  steps and seed), the joint ones with the latent means of that benchmark's frozen encoders as extra
  targets; only actions are executed. Made by `scripts/results/policy.sh`.
source: policy
encoder_benchmark: metaworld
script: scripts/results/policy.sh
