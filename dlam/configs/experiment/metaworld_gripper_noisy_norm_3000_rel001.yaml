name: metaworld_gripper_noisy_norm_3000_rel001
kind: pretrain
title: "ALAM and DLAM with a fifth of the paper's relation weights, three training seeds"
description: >-
  The section above's alam and dlam with the composition and reversal weights at 0.01 instead of
  the paper's 0.05 (`model.comp_coef=0.01 model.rev_coef=0.01`), training seeds 0, 1 and 2,
  everything else the same. With `scale_invariant_relations` each relation term is a relative
  error, not the paper's absolute discrepancy between means whose size the prior sets, so the
  paper's weight does not carry over to it; and in the section above ALAM, which is LAM with
  relation terms, has the smaller gap over z = 0 in every seed. Made by `dlam-experiment
  metaworld_gripper_noisy_norm_3000_rel001` (run as one job per variant with `--only pretrain
  alam` and `--only pretrain dlam`, then once more for the comparisons).
comparison: true
vars:
  output: "runs/results/metaworld_gripper_noisy_norm_3000_rel001"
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
  collect: ["data.path=${vars.data}", "data.episodes_per_task=2", "data.max_episode_steps=150",
    "data.cameras=[${vars.camera}]", "data.heldout_fraction=0.1", "data.action_noise_std=0.5",
    "data.action_noise_hold_steps=10"]
  pretrain: ["data=metaworld", "data.path=${vars.data}", "sampler.gaps=10",
    "model_size.fusion=early", "trainer.steps=3000", "trainer.batch_size=16", "optim.lr=1e-3",
    "optim.warmup_steps=40", "model.scale_invariant_relations=true",
    "model_size.decoder_latent_norm=true", "model.comp_coef=0.01", "model.rev_coef=0.01"]
  variants: [alam, dlam]
  seeds: [0, 1, 2]
  compare: ["data_path=${vars.data}", "camera=${vars.camera}", "gap=10", "num_windows=128",
    "precision=auto"]
  compare_options: ["plots=true"]
