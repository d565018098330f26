name: metaworld_wrist_mt45_test
kind: pretrain
title: "The test split: the same six checkpoints on five tasks they never saw, new collection seed"
description: >-
  The six checkpoints of the section above, evaluated once on a test split that no choice of
  the protocol has looked at: noisy-expert wrist-camera video of the five held-out tasks
  (bin-picking, box-close, hand-insert, door-lock, door-unlock), four episodes per task collected
  with another seed than every training and validation episode (`data.seed=20`: other initial
  states), otherwise collected and measured as the validation windows above (150 steps, the same
  action noise, 128 windows, gap 10), the windows drawn from every episode (`split=null`). Set
  the two tables side by side: what holds on the validation windows and not here did not
  transfer to unseen tasks. Run in the session of the section above (its checkpoints do not
  outlive it). Made by `dlam-experiment metaworld_wrist_mt45_test`.
comparison: true
validation: metaworld_wrist_mt45
vars:
  output: "runs/results/metaworld_wrist_mt45_test"
  trained: "runs/results/metaworld_wrist_mt45/seed0"
  data: "${vars.output}/data"
  camera: "gripperPOV"
run:
  output: "${vars.output}"
  env:
    MUJOCO_GL: "osmesa"
  run_info:
    steps: "3000"
    seeds: "{seeds}"
    variants: "{variants}"
    checkpoints: "${vars.trained}"
    collect: "{collect}"
    evaluate: "{compare}"
  collect: ["data.path=${vars.data}",
    "data.tasks=[bin-picking,box-close,hand-insert,door-lock,door-unlock]",
    "data.episodes_per_task=4", "data.seed=20", "data.max_episode_steps=150",
    "data.cameras=[${vars.camera}]", "data.heldout_fraction=0.0", "data.action_noise_std=0.5",
    "data.action_noise_hold_steps=10"]
  pretrain: []
  runs:
    lam: {path: "${vars.trained}/lam"}
    alam: {path: "${vars.trained}/alam"}
    dlam_no_relations: {path: "${vars.trained}/dlam_no_relations"}
    dlam_mean_only: {path: "${vars.trained}/dlam_mean_only"}
    dlam_rho0: {path: "${vars.trained}/dlam_rho0"}
    dlam: {path: "${vars.trained}/dlam"}
  seeds: [0]
  compare: ["data_path=${vars.data}", "camera=${vars.camera}", "gap=10", "num_windows=128",
    "precision=auto", "split=null"]
  compare_options: ["plots=true"]
