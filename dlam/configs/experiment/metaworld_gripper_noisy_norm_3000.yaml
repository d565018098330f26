name: metaworld_gripper_noisy_norm_3000
kind: pretrain
title: "The six variants under the candidate protocol at 3000 steps"
description: >-
  The section above with twice the steps: 3000 per variant, seed 0, each variant trained anew
  except dlam, whose row is the noisy-expert probes' dlam_latent_norm_3000 run (linked by the
  runner after checking that its saved config is this run's). Made by `dlam-experiment
  metaworld_gripper_noisy_norm_3000`.
comparison: true
vars:
  output: "runs/results/metaworld_gripper_noisy_norm_3000"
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
  variants: [lam, alam, dlam_no_relations, dlam_mean_only, dlam_rho0, dlam]
  seeds: [0]
  links:
    seed0/dlam: "runs/results/metaworld_gripper_noisy_probes/seed0/dlam_latent_norm_3000"
  compare: ["data_path=${vars.data}", "camera=${vars.camera}", "gap=10", "num_windows=128",
    "precision=auto"]
  compare_options: ["plots=true"]
