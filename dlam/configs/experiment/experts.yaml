name: experts
kind: printouts
title: "Scripted experts"
description: >-
  Success of the scripted experts that make the demonstrations (no demonstration files can be
  downloaded here): the command's printout, one line per task. Made by `dlam-experiment experts`.
run:
  output: runs/results/experts
  env:
    MUJOCO_GL: "osmesa"
  printouts:
    libero_object: dlam.envs.libero_experts --suite libero_object --tasks all --init-states 0:50
    libero_spatial: dlam.envs.libero_experts --suite libero_spatial --tasks all --init-states 0:50
    robosuite: dlam.envs.robosuite_expert_success --task Lift Stack PickPlaceCan --episodes 20 --seed 0
