name: libero_policy
kind: pretrain
title: "LIBERO-Object demonstrations from sampled placements"
description: >-
  The demonstrations of the LIBERO policy transfer below: the pick-and-place expert on all 10
  LIBERO-Object tasks, ten episodes per task, each from a placement LIBERO samples with the
  episode's seed (not one of the 50 evaluation init states), agent view at 64 px rendered as the
  openpi evaluation renders (256 px, shadows and reflections); frame gap k = 10, the paper's
  presets, held-out episodes. lam and dlam are pretrained on its video and their frozen encoders
  label the policies' latent targets. Made by `scripts/results/libero_policy.sh`.
comparison: true
script: scripts/results/libero_policy.sh
