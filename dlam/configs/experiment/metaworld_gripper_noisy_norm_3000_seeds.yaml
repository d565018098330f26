name: metaworld_gripper_noisy_norm_3000_seeds
kind: pretrain
title: "LAM, ALAM and DLAM over three training seeds under the candidate protocol at 3000 steps"
description: >-
  The section above for lam, alam and dlam (the paper's main comparison) with training seeds 0, 1
  and 2 (the data and the held-out windows are the same in every seed; seed 0 is the section
  above's runs, linked by the runner after checking their saved configs). Made by `dlam-experiment
  metaworld_gripper_noisy_norm_3000_seeds`.
comparison: true
vars:
  output: "runs/results/metaworld_gripper_noisy_norm_3000_seeds"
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
    "model_size.decoder_latent_norm=true"]
  variants: [lam, alam, dlam]
  seeds: [0, 1, 2]
  links:
    seed0/lam: "runs/results/metaworld_gripper_noisy_norm_3000/seed0/lam"
    seed0/alam: "runs/results/metaworld_gripper_noisy_norm_3000/seed0/alam"
    seed0/dlam: "runs/results/metaworld_gripper_noisy_probes/seed0/dlam_latent_norm_3000"
  compare: ["data_path=${vars.data}", "camera=${vars.camera}", "gap=10", "num_windows=128",
    "precision=auto"]
  compare_options: ["plots=true"]
