name: metaworld_gripper_noisy
kind: pretrain
title: "MetaWorld with the wrist camera, experts with held action noise"
description: >-
  The wrist-camera recipe (all 50 tasks, two episodes each, 150 steps, gripperPOV, 64 px, k = 10)
  with Gaussian noise of standard deviation 0.5 added to the scripted experts' actions, each draw
  held for 10 steps (`data.action_noise_std=0.5 data.action_noise_hold_steps=10`, a change of the
  data, not of the method). A scripted expert is a function of the state, so on clean expert video
  the next frames follow largely from the current one, and a clean episode ends in a robot that
  holds still; held noise makes the motion over a gap something the source frame does not reveal,
  as a human operator's is. The probe target is the executed (noisy) action. lam,
  dlam_no_relations and dlam with scale-invariant relations, seed 0. Made by `dlam-experiment
  metaworld_gripper_noisy`; the collection was run first by hand with the collect overrides of the
  run below, and its wall time is the process's elapsed time.
comparison: false
vars:
  output: "runs/results/metaworld_gripper_noisy"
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
    "data.cameras=[${vars.camera}]", "data.heldout_fraction=0.1", "data.action_noise_std=0.5",
    "data.action_noise_hold_steps=10"]
  pretrain: ["data=metaworld", "data.path=${vars.data}", "sampler.gaps=10",
    "model_size.fusion=early", "trainer.steps=1500", "trainer.batch_size=16", "optim.lr=1e-3",
    "optim.warmup_steps=40", "model.scale_invariant_relations=true"]
  variants: [lam, dlam_no_relations, dlam]
  seeds: [0]
  compare: ["data_path=${vars.data}", "camera=${vars.camera}", "gap=10", "num_windows=128",
    "precision=auto"]
  compare_options: ["plots=true"]
