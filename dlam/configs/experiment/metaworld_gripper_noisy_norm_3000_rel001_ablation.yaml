name: metaworld_gripper_noisy_norm_3000_rel001_ablation
kind: pretrain
title: >-
  The four variants with relation terms at a fifth of the paper's relation weights (seeds 0 and 1)
description: >-
  The section above's seeds 0 and 1 with dlam_mean_only and dlam_rho0 trained the same way, so
  that the ablation rows share the weights (alam and dlam are the section above's runs; the runner
  links every run after checking its saved config). Made by `dlam-experiment
  metaworld_gripper_noisy_norm_3000_rel001_ablation` (dlam_mean_only and dlam_rho0 were pretrained
  into the section above's folder with `--only pretrain`).
comparison: true
vars:
  output: "runs/results/metaworld_gripper_noisy_norm_3000_rel001_ablation"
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
  variants: [alam, dlam_mean_only, dlam_rho0, dlam]
  seeds: [0, 1]
  links:
    seed0/alam: "runs/results/metaworld_gripper_noisy_norm_3000_rel001/seed0/alam"
    seed0/dlam_mean_only: "runs/results/metaworld_gripper_noisy_norm_3000_rel001/seed0/dlam_mean_only"
    seed0/dlam_rho0: "runs/results/metaworld_gripper_noisy_norm_3000_rel001/seed0/dlam_rho0"
    seed0/dlam: "runs/results/metaworld_gripper_noisy_norm_3000_rel001/seed0/dlam"
    seed1/alam: "runs/results/metaworld_gripper_noisy_norm_3000_rel001/seed1/alam"
    seed1/dlam_mean_only: "runs/results/metaworld_gripper_noisy_norm_3000_rel001/seed1/dlam_mean_only"
    seed1/dlam_rho0: "runs/results/metaworld_gripper_noisy_norm_3000_rel001/seed1/dlam_rho0"
    seed1/dlam: "runs/results/metaworld_gripper_noisy_norm_3000_rel001/seed1/dlam"
  compare: ["data_path=${vars.data}", "camera=${vars.camera}", "gap=10", "num_windows=128",
    "precision=auto"]
  compare_options: ["plots=true"]
