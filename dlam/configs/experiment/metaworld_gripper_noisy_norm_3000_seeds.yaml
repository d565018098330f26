name: metaworld_gripper_noisy_norm_3000_seeds
kind: pretrain
title: "LAM, ALAM and DLAM over three training seeds under the candidate protocol at 3000 steps"
description: >-
  The section above for lam, alam and dlam (the paper's main comparison) with training seeds 0, 1
  and 2 (the data and the held-out windows are the same in every seed; seed 0 is the section above's
  runs, linked by the script after checking their saved configs). Made by `CAMERA=gripperPOV
  STEPS=3000 NOISE=0.5 DATA=runs/results/metaworld_gripper_noisy/data
  EXTRA="model.scale_invariant_relations=true model_size.decoder_latent_norm=true"
  OUT=runs/results/metaworld_gripper_noisy_norm_3000_seeds VARIANTS="lam alam dlam" SEEDS="0 1 2"
  REUSE="seed0/lam=runs/results/metaworld_gripper_noisy_norm_3000/seed0/lam
  seed0/alam=runs/results/metaworld_gripper_noisy_norm_3000/seed0/alam
  seed0/dlam=runs/results/metaworld_gripper_noisy_probes/seed0/dlam_latent_norm_3000"
  scripts/results/metaworld.sh`.
comparison: true
script: scripts/results/metaworld.sh
environment:
  CAMERA: "gripperPOV"
  STEPS: "3000"
  NOISE: "0.5"
  DATA: "runs/results/metaworld_gripper_noisy/data"
  EXTRA: "model.scale_invariant_relations=true model_size.decoder_latent_norm=true"
  OUT: "runs/results/metaworld_gripper_noisy_norm_3000_seeds"
  VARIANTS: "lam alam dlam"
  SEEDS: "0 1 2"
  REUSE: >-
    seed0/lam=runs/results/metaworld_gripper_noisy_norm_3000/seed0/lam
    seed0/alam=runs/results/metaworld_gripper_noisy_norm_3000/seed0/alam
    seed0/dlam=runs/results/metaworld_gripper_noisy_probes/seed0/dlam_latent_norm_3000
