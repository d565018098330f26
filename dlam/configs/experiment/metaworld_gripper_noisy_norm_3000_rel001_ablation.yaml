name: metaworld_gripper_noisy_norm_3000_rel001_ablation
kind: pretrain
title: >-
  The four variants with relation terms at a fifth of the paper's relation weights (seeds 0 and 1)
description: >-
  The section above's seeds 0 and 1 with dlam_mean_only and dlam_rho0 trained the same way, so that
  the ablation rows share the weights (alam and dlam are the section above's runs; the script links
  every run after checking its saved config). Made by `CAMERA=gripperPOV STEPS=3000 NOISE=0.5
  DATA=runs/results/metaworld_gripper_noisy/data EXTRA="model.scale_invariant_relations=true
  model_size.decoder_latent_norm=true model.comp_coef=0.01 model.rev_coef=0.01"
  OUT=runs/results/metaworld_gripper_noisy_norm_3000_rel001_ablation VARIANTS="alam dlam_mean_only
  dlam_rho0 dlam" SEEDS="0 1"
  REUSE="seed0/alam=runs/results/metaworld_gripper_noisy_norm_3000_rel001/seed0/alam
  seed0/dlam_mean_only=runs/results/metaworld_gripper_noisy_norm_3000_rel001/seed0/dlam_mean_only
  seed0/dlam_rho0=runs/results/metaworld_gripper_noisy_norm_3000_rel001/seed0/dlam_rho0
  seed0/dlam=runs/results/metaworld_gripper_noisy_norm_3000_rel001/seed0/dlam
  seed1/alam=runs/results/metaworld_gripper_noisy_norm_3000_rel001/seed1/alam
  seed1/dlam_mean_only=runs/results/metaworld_gripper_noisy_norm_3000_rel001/seed1/dlam_mean_only
  seed1/dlam_rho0=runs/results/metaworld_gripper_noisy_norm_3000_rel001/seed1/dlam_rho0
  seed1/dlam=runs/results/metaworld_gripper_noisy_norm_3000_rel001/seed1/dlam"
  scripts/results/metaworld.sh` (dlam_mean_only and dlam_rho0 were pretrained into the section
  above's folder with `PRETRAIN_ONLY=1`).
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
  OUT: "runs/results/metaworld_gripper_noisy_norm_3000_rel001_ablation"
  VARIANTS: "alam dlam_mean_only dlam_rho0 dlam"
  SEEDS: "0 1"
  REUSE: >-
    seed0/alam=runs/results/metaworld_gripper_noisy_norm_3000_rel001/seed0/alam
    seed0/dlam_mean_only=runs/results/metaworld_gripper_noisy_norm_3000_rel001/seed0/dlam_mean_only
    seed0/dlam_rho0=runs/results/metaworld_gripper_noisy_norm_3000_rel001/seed0/dlam_rho0
    seed0/dlam=runs/results/metaworld_gripper_noisy_norm_3000_rel001/seed0/dlam
    seed1/alam=runs/results/metaworld_gripper_noisy_norm_3000_rel001/seed1/alam
    seed1/dlam_mean_only=runs/results/metaworld_gripper_noisy_norm_3000_rel001/seed1/dlam_mean_only
    seed1/dlam_rho0=runs/results/metaworld_gripper_noisy_norm_3000_rel001/seed1/dlam_rho0
    seed1/dlam=runs/results/metaworld_gripper_noisy_norm_3000_rel001/seed1/dlam
