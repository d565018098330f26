name: policy_mt50
kind: policy
title: "Policy transfer on MetaWorld: all four tiers (MT50)"
description: >-
  The policies of the section above, not retrained, evaluated on all 50 MT50 tasks (fewer episodes
  per task), so that every tier of the paper's Table 1 has a value. Made by `dlam-experiment
  policy_mt50`.
  Not a valid transfer measurement: the demonstrations were rendered from the default corner2 pose
  and the policies evaluated with the ALAM protocol's moved corner2, a viewpoint they never saw
  (the runner now refuses that unless `allow_render_mismatch=true`, which this record sets to
  reproduce it), and targets were not normalised (`policy.normalization=none`).
source: policy_mt50
encoder_benchmark: metaworld
vars:
  output: "runs/results/policy_mt50"
  pretrained: "runs/results/metaworld"
  data: "${vars.pretrained}/data"
  trained: "runs/results/policy"
run:
  output: "${vars.output}"
  env:
    MUJOCO_GL: "osmesa"
  run_info:
    steps: "1500"
    seed: "{seeds}"
    policies: "{policies}"
    pretrained: "${vars.pretrained}"
    trained: "${vars.trained}"
    train_policy: "{policy_train}"
    evaluate_policy: "{policy_evaluate}"
  seeds: [0]
  policies: [action_only, dlam]
  pretrained: "${vars.pretrained}"
  policy_data: "${vars.data}"
  trained_root: "${vars.trained}"
  policy_train: ["data_path=${vars.data}", "split=null", "trainer.steps=1500",
    "trainer.batch_size=32", "optim.warmup_steps=100", "policy.normalization=none"]
  policy_evaluate: ["protocol=alam", "suite=mt50", "episodes_per_task=2",
    "allow_render_mismatch=true"]
