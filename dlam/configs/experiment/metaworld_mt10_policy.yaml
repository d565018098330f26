name: metaworld_mt10_policy
kind: policy
title: "Policy transfer on MetaWorld MT10 with matched cameras: the action-only baseline"
description: >-
  The first policy benchmark whose demonstrations and evaluation render the same cameras: the
  scripted experts on the ten MT10 tasks, twenty clean episodes per task, collected through the
  ALAM protocol's env preset (`data.env_preset=alam`: corner2 moved to the release's position) with
  the wrist camera as a second view, 64 px; the action-only flow-matching policy (actions, state
  and instructions normalised per dimension) trained on every episode, then evaluated under the
  ALAM protocol (seed 10, 200 steps, re-planning every 5 actions) on twenty episodes per task, the
  evaluation refusing any camera or render setting that differs from the demonstrations'. The
  evaluation's env seeds differ from the collection's, so every evaluated placement is unseen.
  Departure from the protocol: the wrist camera as a second view. Made by `dlam-experiment
  metaworld_mt10_policy`.
source: metaworld_mt10_policy
vars:
  output: "runs/results/metaworld_mt10_policy"
  data: "${vars.output}/data"
  steps: "6000"
run:
  output: "${vars.output}"
  env:
    MUJOCO_GL: "osmesa"
  run_info:
    steps: "${vars.steps}"
    seed: "{seeds}"
    policies: "{policies}"
    collect: "{collect}"
    train_policy: "{policy_train}"
    evaluate_policy: "{policy_evaluate}"
  collect: ["data.path=${vars.data}", "data.env_preset=alam",
    "data.tasks=[reach,push,pick-place,door-open,drawer-open,drawer-close,button-press-topdown,peg-insert-side,window-open,window-close]",
    "data.episodes_per_task=20", "data.max_episode_steps=200", "data.heldout_fraction=0.1"]
  seeds: [0, 1]
  policies: [action_only]
  policy_train: ["data_path=${vars.data}", "split=null", "trainer.steps=${vars.steps}",
    "trainer.batch_size=32", "optim.warmup_steps=100"]
  policy_evaluate: ["protocol=alam", "suite=mt10", "episodes_per_task=20"]
