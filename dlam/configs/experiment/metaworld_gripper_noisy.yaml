name: metaworld_gripper_noisy
kind: pretrain
title: "MetaWorld with the wrist camera, experts with held action noise"
description: >-
  The wrist-camera recipe (all 50 tasks, two episodes each, 150 steps, gripperPOV, 64 px, k = 10)
  with Gaussian noise of standard deviation 0.5 added to the scripted experts' actions, each draw
  held for 10 steps (`data.action_noise_std=0.5 data.action_noise_hold_steps=10`, a change of the
  data, not of the method). A scripted expert is a function of the state, so on clean expert video
  the next frames follow largely from the current one, and a clean episode ends in a robot that
  holds still; held noise makes the motion over a gap something the source frame does not reveal, as
  a human operator's is. The probe target is the executed (noisy) action. lam, dlam_no_relations and
  dlam with scale-invariant relations, seed 0. Made by `CAMERA=gripperPOV STEPS=1500 NOISE=0.5
  OUT=runs/results/metaworld_gripper_noisy EXTRA=model.scale_invariant_relations=true VARIANTS="lam
  dlam_no_relations dlam" scripts/results/metaworld.sh`; the collection was run first by hand with
  the script's collect overrides, and its wall time is the process's elapsed time.
comparison: false
script: scripts/results/metaworld.sh
environment:
  CAMERA: "gripperPOV"
  STEPS: "1500"
  NOISE: "0.5"
  OUT: "runs/results/metaworld_gripper_noisy"
  EXTRA: "model.scale_invariant_relations=true"
  VARIANTS: "lam dlam_no_relations dlam"
