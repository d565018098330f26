name: metaworld_gripper_noisy_norm
kind: pretrain
title: >-
  The six variants on the noisy-expert wrist-camera video, the decoder reading the means at unit
  scale
description: >-
  The candidate protocol of issue 7, every variant with the same settings: the noisy-expert
  wrist-camera video, early fusion, `model.scale_invariant_relations=true` and
  `model_size.decoder_latent_norm=true` (both departures; the first changes only variants with
  relation terms), 1500 steps, seed 0. The dlam row is the noisy-expert probes' dlam_latent_norm run
  (linked: the same overrides;
  `REUSE="seed0/dlam=runs/results/metaworld_gripper_noisy_probes/seed0/dlam_latent_norm"` makes the
  link after checking that its saved config is this run's). Made by `CAMERA=gripperPOV STEPS=1500
  NOISE=0.5 DATA=runs/results/metaworld_gripper_noisy/data
  EXTRA="model.scale_invariant_relations=true model_size.decoder_latent_norm=true"
  OUT=runs/results/metaworld_gripper_noisy_norm scripts/results/metaworld.sh`.
comparison: true
script: scripts/results/metaworld.sh
environment:
  CAMERA: "gripperPOV"
  STEPS: "1500"
  NOISE: "0.5"
  DATA: "runs/results/metaworld_gripper_noisy/data"
  EXTRA: "model.scale_invariant_relations=true model_size.decoder_latent_norm=true"
  OUT: "runs/results/metaworld_gripper_noisy_norm"
