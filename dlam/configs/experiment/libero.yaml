name: libero
kind: pretrain
title: "LIBERO-Object scripted-expert video"
description: >-
  All 10 LIBERO-Object tasks, the pick-and-place expert's rollouts from fixed init states (three
  per task, all successful), agent-view camera, 64 px, frame gap k = 10, the paper's presets;
  held-out windows come from held-out episodes. Two variants (lam, dlam) for the compute budget
  at hand. Made by `dlam-experiment libero`.
comparison: true
vars:
  output: "runs/results/libero"
  data: "${vars.output}/data"
  suite: "libero_object"
  camera: "agentview"
run:
  output: "${vars.output}"
  env:
    MUJOCO_GL: "osmesa"
  run_info:
    suite: "${vars.suite}"
    steps: "800"
    seed: "{seeds}"
    variants: "{variants}"
    collect: "{collect}"
    pretrain: "{pretrain}"
    evaluate: "{compare}"
  collect: ["data=libero", "data.path=${vars.data}", "data.suite=${vars.suite}",
    "data.episodes_per_task=3", "data.cameras=[${vars.camera}]", "data.resolution=64",
    "data.heldout_fraction=0.1"]
  pretrain: ["data=libero", "data.path=${vars.data}", "sampler.gaps=10", "model_size.fusion=early",
    "trainer.steps=800", "trainer.batch_size=16", "optim.lr=1e-3", "optim.warmup_steps=40"]
  variants: [lam, dlam]
  seeds: [0]
  compare: ["data_path=${vars.data}", "camera=${vars.camera}", "gap=10", "num_windows=128",
    "precision=auto"]
  compare_options: ["plots=true"]
