name: metaworld_gripper_si
kind: pretrain
title: "Departure probe: scale-invariant relation losses on MetaWorld with the wrist camera"
description: >-
  The wrist-camera probe's data, budget and seed with `model.scale_invariant_relations=true`. Only
  variants with relation terms change under the switch, so lam and dlam_no_relations are the
  wrist-camera probe's own runs (linked, not retrained); alam, dlam_mean_only, dlam_rho0 and dlam
  are retrained with it. Made by `dlam-experiment metaworld_gripper_si` (with lam and
  dlam_no_relations linked from runs/results/metaworld_gripper/seed0).
comparison: true
vars:
  output: "runs/results/metaworld_gripper_si"
  data: "runs/results/metaworld_gripper/data"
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
    "optim.warmup_steps=40", "model.scale_invariant_relations=true"]
  variants: [lam, alam, dlam_no_relations, dlam_mean_only, dlam_rho0, dlam]
  seeds: [0]
  compare: ["data_path=${vars.data}", "camera=${vars.camera}", "gap=10", "num_windows=128",
    "precision=auto"]
  compare_options: ["plots=true"]
