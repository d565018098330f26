name: metaworld_gripper_candidate
kind: pretrain
title: >-
  The six variants under the candidate protocol at a fifth of the paper's relation weights, three
  training seeds
description: >-
  The candidate protocol of issue 7 as one table: all six variants, the noisy-expert wrist-camera
  video, early fusion, `model.scale_invariant_relations=true`,
  `model_size.decoder_latent_norm=true`, relation weights 0.01 (inert for lam and dlam_no_relations,
  which have no relation terms), 3000 steps, training seeds 0, 1 and 2, every seed compared on the
  same held-out windows. alam and dlam (every seed) and dlam_mean_only and dlam_rho0 (seeds 0 and 1)
  are the two sections above's runs, linked by the script after checking their saved configs; lam,
  dlam_no_relations and seed 2 of dlam_mean_only and dlam_rho0 were pretrained for it, in two jobs
  side by side with `PRETRAIN_ONLY=1`. Made by `CAMERA=gripperPOV STEPS=3000 NOISE=0.5
  DATA=runs/results/metaworld_gripper_noisy/data EXTRA="model.scale_invariant_relations=true
  model_size.decoder_latent_norm=true model.comp_coef=0.01 model.rev_coef=0.01"
  OUT=runs/results/metaworld_gripper_candidate SEEDS="0 1 2"
  REUSE="seed0/alam=runs/results/metaworld_gripper_noisy_norm_3000_rel001/seed0/alam
  seed0/dlam_mean_only=runs/results/metaworld_gripper_noisy_norm_3000_rel001/seed0/dlam_mean_only
  seed0/dlam_rho0=runs/results/metaworld_gripper_noisy_norm_3000_rel001/seed0/dlam_rho0
  seed0/dlam=runs/results/metaworld_gripper_noisy_norm_3000_rel001/seed0/dlam
  seed1/alam=runs/results/metaworld_gripper_noisy_norm_3000_rel001/seed1/alam
  seed1/dlam_mean_only=runs/results/metaworld_gripper_noisy_norm_3000_rel001/seed1/dlam_mean_only
  seed1/dlam_rho0=runs/results/metaworld_gripper_noisy_norm_3000_rel001/seed1/dlam_rho0
  seed1/dlam=runs/results/metaworld_gripper_noisy_norm_3000_rel001/seed1/dlam
  seed2/alam=runs/results/metaworld_gripper_noisy_norm_3000_rel001/seed2/alam
  seed2/dlam=runs/results/metaworld_gripper_noisy_norm_3000_rel001/seed2/dlam"
  scripts/results/metaworld.sh`.
comparison: true
script: scripts/results/metaworld.sh
environment:
  CAMERA: "gripperPOV"
  STEPS: "3000"
  NOISE: "0.5"
  DATA: "runs/results/metaworld_gripper_noisy/data"
  EXTRA: >-
    model.scale_invariant_relations=true model_size.decoder_latent_norm=true model.comp_coef=0.01
    model.rev_coef=0.01
  OUT: "runs/results/metaworld_gripper_candidate"
  SEEDS: "0 1 2"
  REUSE: >-
    seed0/alam=runs/results/metaworld_gripper_noisy_norm_3000_rel001/seed0/alam
    seed0/dlam_mean_only=runs/results/metaworld_gripper_noisy_norm_3000_rel001/seed0/dlam_mean_only
    seed0/dlam_rho0=runs/results/metaworld_gripper_noisy_norm_3000_rel001/seed0/dlam_rho0
    seed0/dlam=runs/results/metaworld_gripper_noisy_norm_3000_rel001/seed0/dlam
    seed1/alam=runs/results/metaworld_gripper_noisy_norm_3000_rel001/seed1/alam
    seed1/dlam_mean_only=runs/results/metaworld_gripper_noisy_norm_3000_rel001/seed1/dlam_mean_only
    seed1/dlam_rho0=runs/results/metaworld_gripper_noisy_norm_3000_rel001/seed1/dlam_rho0
    seed1/dlam=runs/results/metaworld_gripper_noisy_norm_3000_rel001/seed1/dlam
    seed2/alam=runs/results/metaworld_gripper_noisy_norm_3000_rel001/seed2/alam
    seed2/dlam=runs/results/metaworld_gripper_noisy_norm_3000_rel001/seed2/dlam
