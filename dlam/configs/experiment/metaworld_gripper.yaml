name: metaworld_gripper
kind: pretrain
title: "MetaWorld with the wrist camera (gripperPOV): a protocol probe"
description: >-
  The same data recipe (tasks, episodes, gap) as the MetaWorld benchmark, filmed by the camera on
  the gripper, so that the arm's motion moves the whole frame (as the pan does in the synthetic
  benchmark). It was trained for more steps than the corner2 runs (see below), so camera and
  budget are confounded. Made by `dlam-experiment metaworld_gripper`.
comparison: true
vars:
  output: "runs/results/metaworld_gripper"
  data: "${vars.output}/data"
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
  collect: ["data.path=${vars.data}", "data.episodes_per_task=2", "data.max_episode_steps=150",
    "data.cameras=[${vars.camera}]", "data.heldout_fraction=0.1"]
  pretrain: ["data=metaworld", "data.path=${vars.data}", "sampler.gaps=10",
    "model_size.fusion=early", "trainer.steps=1500", "trainer.batch_size=16", "optim.lr=1e-3",
    "optim.warmup_steps=40"]
  variants: [lam, alam, dlam_no_relations, dlam]
  seeds: [0]
  compare: ["data_path=${vars.data}", "camera=${vars.camera}", "gap=10", "num_windows=128",
    "precision=auto"]
  compare_options: ["plots=true"]
