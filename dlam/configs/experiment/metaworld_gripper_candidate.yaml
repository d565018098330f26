name: metaworld_gripper_candidate
kind: pretrain
title: >-
  The six variants under the candidate protocol at a fifth of the paper's relation weights, three
  training seeds
description: >-
  The candidate protocol as one table: all six variants, the noisy-expert wrist-camera
  video, early fusion, `model.scale_invariant_relations=true`,
  `model_size.decoder_latent_norm=true`, relation weights 0.01 (inert for lam and
  dlam_no_relations, which have no relation terms), 3000 steps, training seeds 0, 1 and 2, every
  seed compared on the same held-out windows. alam and dlam (every seed) and dlam_mean_only and
  dlam_rho0 (seeds 0 and 1) are the two sections above's runs, linked by the runner after checking
  their saved configs; lam, dlam_no_relations and seed 2 of dlam_mean_only and dlam_rho0 were
  pretrained for it, in two jobs side by side with `--only pretrain`. Made by `dlam-experiment
  metaworld_gripper_candidate`.
comparison: true
vars:
  output: "runs/results/metaworld_gripper_candidate"
  data: "runs/results/metaworld_gripper_noisy/data"
  camera: "gripperPOV"
run:
  output: "${vars.output}"
  env:
    MUJOCO_GL: "osmesa"
  run_info:
    steps: "3000"
    seeds: "{seeds}"
    variants: "{variants}"
    collect: "{collect}"
    pretrain: "{pretrain}"
    evaluate: "{compare}"
    reuse: "{links}"
  collect: ["data.path=${vars.data}", "data.episodes_per_task=2", "data.max_episode_steps=150",
    "data.cameras=[${vars.camera}]", "data.heldout_fraction=0.1", "data.action_noise_std=0.5",
    "data.action_noise_hold_steps=10"]
  pretrain: ["data=metaworld", "data.path=${vars.data}", "sampler.gaps=10",
    "model_size.fusion=early", "trainer.steps=3000", "trainer.batch_size=16", "optim.lr=1e-3",
    "optim.warmup_steps=40", "model.scale_invariant_relations=true",
    "model_size.decoder_latent_norm=true", "model.comp_coef=0.01", "model.rev_coef=0.01"]
  variants: [lam, alam, dlam_no_relations, dlam_mean_only, dlam_rho0, dlam]
  seeds: [0, 1, 2]
  links:
    seed0/alam: "runs/results/metaworld_gripper_noisy_norm_3000_rel001/seed0/alam"
    seed0/dlam_mean_only: "runs/results/metaworld_gripper_noisy_norm_3000_rel001/seed0/dlam_mean_only"
    seed0/dlam_rho0: "runs/results/metaworld_gripper_noisy_norm_3000_rel001/seed0/dlam_rho0"
    seed0/dlam: "runs/results/metaworld_gripper_noisy_norm_3000_rel001/seed0/dlam"
    seed1/alam: "runs/results/metaworld_gripper_noisy_norm_3000_rel001/seed1/alam"
    seed1/dlam_mean_only: "runs/results/metaworld_gripper_noisy_norm_3000_rel001/seed1/dlam_mean_only"
    seed1/dlam_rho0: "runs/results/metaworld_gripper_noisy_norm_3000_rel001/seed1/dlam_rho0"
    seed1/dlam: "runs/results/metaworld_gripper_noisy_norm_3000_rel001/seed1/dlam"
    seed2/alam: "runs/results/metaworld_gripper_noisy_norm_3000_rel001/seed2/alam"
    seed2/dlam: "runs/results/metaworld_gripper_noisy_norm_3000_rel001/seed2/dlam"
  compare: ["data_path=${vars.data}", "camera=${vars.camera}", "gap=10", "num_windows=128",
    "precision=auto"]
  compare_options: ["plots=true"]
