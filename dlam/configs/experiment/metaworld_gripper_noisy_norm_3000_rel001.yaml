name: metaworld_gripper_noisy_norm_3000_rel001
kind: pretrain
title: "ALAM and DLAM with a fifth of the paper's relation weights, three training seeds"
description: >-
  The section above's alam and dlam with the composition and reversal weights at 0.01 instead of the
  paper's 0.05 (`model.comp_coef=0.01 model.rev_coef=0.01`), training seeds 0, 1 and 2, everything
  else the same. With `scale_invariant_relations` each relation term is a relative error, not the
  paper's absolute discrepancy between means whose size the prior sets, so the paper's weight does
  not carry over to it; and in the section above ALAM, which is LAM with relation terms, has the
  smaller gap over z = 0 in every seed. Made by `CAMERA=gripperPOV STEPS=3000 NOISE=0.5
  DATA=runs/results/metaworld_gripper_noisy/data EXTRA="model.scale_invariant_relations=true
  model_size.decoder_latent_norm=true model.comp_coef=0.01 model.rev_coef=0.01"
  OUT=runs/results/metaworld_gripper_noisy_norm_3000_rel001 VARIANTS="alam dlam" SEEDS="0 1 2"
  scripts/results/metaworld.sh` (run as one job per variant with `PRETRAIN_ONLY=1`, then once more
  for the comparisons).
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
  OUT: "runs/results/metaworld_gripper_noisy_norm_3000_rel001"
  VARIANTS: "alam dlam"
  SEEDS: "0 1 2"
