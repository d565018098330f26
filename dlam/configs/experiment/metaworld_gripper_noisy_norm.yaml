name: metaworld_gripper_noisy_norm
kind: pretrain
title: >-
  The six variants on the noisy-expert wrist-camera video, the decoder reading the means at unit
  scale
description: >-
  The candidate protocol, every variant with the same settings: the noisy-expert
  wrist-camera video, early fusion, `model.scale_invariant_relations=true` and
  `model_size.decoder_latent_norm=true` (both departures; the first changes only variants with
  relation terms), 1500 steps, seed 0. The dlam row is the noisy-expert probes' dlam_latent_norm
  run (linked: the same overrides; the runner makes the link after checking that its saved config
  is this run's). Made by `dlam-experiment metaworld_gripper_noisy_norm`.
comparison: true
vars:
  output: "runs/results/metaworld_gripper_noisy_norm"
  data: "runs/results/metaworld_gripper_noisy/data"
  camera: "gripperPOV"
run:
  output: "${vars.output}"
  env:
    MUJOCO_GL: "osmesa"
  run_info:
    steps: "1500"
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
    "model_size.fusion=early", "trainer.steps=1500", "trainer.batch_size=16", "optim.lr=1e-3",
    "optim.warmup_steps=40", "model.scale_invariant_relations=true",
    "model_size.decoder_latent_norm=true"]
  variants: [lam, alam, dlam_no_relations, dlam_mean_only, dlam_rho0, dlam]
  seeds: [0]
  links:
    seed0/dlam: "runs/results/metaworld_gripper_noisy_probes/seed0/dlam_latent_norm"
  compare: ["data_path=${vars.data}", "camera=${vars.camera}", "gap=10", "num_windows=128",
    "precision=auto"]
  compare_options: ["plots=true"]
