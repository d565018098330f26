name: metaworld
kind: pretrain
title: "MetaWorld MT50 scripted-expert video"
description: >-
  All 50 MT50 tasks, scripted experts, corner2 camera, 64 px, frame gap k = 10; held-out windows
  come from held-out episodes. Made by `dlam-experiment metaworld`.
comparison: true
vars:
  output: "runs/results/metaworld"
  data: "${vars.output}/data"
  camera: "corner2"
run:
  output: "${vars.output}"
  env:
    MUJOCO_GL: "osmesa"
  run_info:
    steps: "800"
    seeds: "{seeds}"
    variants: "{variants}"
    collect: "{collect}"
    pretrain: "{pretrain}"
    evaluate: "{compare}"
  collect: ["data.path=${vars.data}", "data.episodes_per_task=2", "data.max_episode_steps=150",
    "data.cameras=[${vars.camera}]", "data.heldout_fraction=0.1"]
  pretrain: ["data=metaworld", "data.path=${vars.data}", "sampler.gaps=10",
    "model_size.fusion=early", "trainer.steps=800", "trainer.batch_size=16", "optim.lr=1e-3",
    "optim.warmup_steps=40"]
  variants: [lam, alam, dlam_no_relations, dlam_mean_only, dlam_rho0, dlam]
  seeds: [0]
  compare: ["data_path=${vars.data}", "camera=${vars.camera}", "gap=10", "num_windows=128",
    "precision=auto"]
  compare_options: ["plots=true"]
