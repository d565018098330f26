name: metaworld_gripper
kind: pretrain
title: "MetaWorld with the wrist camera (gripperPOV): a protocol probe"
description: >-
  The same data recipe (tasks, episodes, gap) as the MetaWorld benchmark, filmed by the camera on
  the gripper, so that the arm's motion moves the whole frame (as the pan does in the synthetic
  benchmark). It was trained for more steps than the corner2 runs (see below), so camera and budget
  are confounded. Made by `CAMERA=gripperPOV STEPS=1500 OUT=runs/results/metaworld_gripper
  scripts/results/metaworld.sh`.
comparison: true
script: scripts/results/metaworld.sh
environment:
  CAMERA: "gripperPOV"
  STEPS: "1500"
  OUT: "runs/results/metaworld_gripper"
