name: metaworld_gripper_si
kind: pretrain
title: "Departure probe: scale-invariant relation losses on MetaWorld with the wrist camera"
description: >-
  The wrist-camera probe's data, budget and seed with `model.scale_invariant_relations=true`. Only
  variants with relation terms change under the switch, so lam and dlam_no_relations are the
  wrist-camera probe's own runs (linked, not retrained); alam, dlam_mean_only, dlam_rho0 and dlam
  are retrained with it. Made by `CAMERA=gripperPOV STEPS=1500
  DATA=runs/results/metaworld_gripper/data OUT=runs/results/metaworld_gripper_si
  EXTRA=model.scale_invariant_relations=true scripts/results/metaworld.sh` (with lam and
  dlam_no_relations linked from runs/results/metaworld_gripper/seed0).
comparison: true
script: scripts/results/metaworld.sh
environment:
  CAMERA: "gripperPOV"
  STEPS: "1500"
  DATA: "runs/results/metaworld_gripper/data"
  OUT: "runs/results/metaworld_gripper_si"
  EXTRA: "model.scale_invariant_relations=true"
