name: libero
kind: pretrain
title: "LIBERO-Object scripted-expert video"
description: >-
  All 10 LIBERO-Object tasks, the pick-and-place expert's rollouts from fixed init states (three per
  task, all successful), agent-view camera, 64 px, frame gap k = 10, the paper's presets; held-out
  windows come from held-out episodes. Two variants (lam, dlam) for the budget of one session. Made
  by `VARIANTS="lam dlam" scripts/results/libero.sh`.
comparison: true
script: scripts/results/libero.sh
environment:
  VARIANTS: "lam dlam"
