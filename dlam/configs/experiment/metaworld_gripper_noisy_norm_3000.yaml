name: metaworld_gripper_noisy_norm_3000
kind: pretrain
title: "The six variants under the candidate protocol at 3000 steps"
description: >-
  The section above with twice the steps: 3000 per variant, seed 0, each variant trained anew except
  dlam, whose row is the noisy-expert probes' dlam_latent_norm_3000 run (linked by the script after
  checking that its saved config is this run's). Made by `CAMERA=gripperPOV STEPS=3000 NOISE=0.5
  DATA=runs/results/metaworld_gripper_noisy/data EXTRA="model.scale_invariant_relations=true
  model_size.decoder_latent_norm=true" OUT=runs/results/metaworld_gripper_noisy_norm_3000
  REUSE="seed0/dlam=runs/results/metaworld_gripper_noisy_probes/seed0/dlam_latent_norm_3000"
  scripts/results/metaworld.sh`.
comparison: true
script: scripts/results/metaworld.sh
environment:
  CAMERA: "gripperPOV"
  STEPS: "3000"
  NOISE: "0.5"
  DATA: "runs/results/metaworld_gripper_noisy/data"
  EXTRA: "model.scale_invariant_relations=true model_size.decoder_latent_norm=true"
  OUT: "runs/results/metaworld_gripper_noisy_norm_3000"
  REUSE: "seed0/dlam=runs/results/metaworld_gripper_noisy_probes/seed0/dlam_latent_norm_3000"
