name: policy
kind: policy
title: "Policy transfer on MetaWorld"
description: >-
  Flow-matching policies trained on the expert episodes of the MetaWorld benchmark above (same
  data, steps and seed), the joint ones with the latent means of that benchmark's frozen encoders
  as extra targets; only actions are executed. Made by `dlam-experiment policy`.
  Not a valid transfer measurement: the demonstrations were rendered from the default corner2 pose
  and the policies evaluated with the ALAM protocol's moved corner2, a viewpoint they never saw
  (the runner now refuses that unless `allow_render_mismatch=true`, which this record sets to
  reproduce it), and targets were not normalised (`policy.normalization=none`).
source: policy
encoder_benchmark: metaworld
vars:
  output: "runs/results/policy"
  pretrained: "runs/results/metaworld"
  data: "${vars.pretrained}/data"
run:
  output: "${vars.output}"
  env:
    MUJOCO_GL: "osmesa"
  run_info:
    steps: "1500"
    seed: "{seeds}"
    policies: "{policies}"
    pretrained: "${vars.pretrained}"
    trained: "${vars.output}"
    train_policy: "{policy_train}"
    evaluate_policy: "{policy_evaluate}"
  seeds: [0]
  policies: [action_only, dlam, alam, lam]
  pretrained: "${vars.pretrained}"
  policy_data: "${vars.data}"
  policy_train: ["data_path=${vars.data}", "split=null", "trainer.steps=1500",
    "trainer.batch_size=32", "optim.warmup_steps=100", "policy.normalization=none"]
  policy_evaluate: ["protocol=alam", "suite=mt10", "episodes_per_task=5",
    "allow_render_mismatch=true"]
