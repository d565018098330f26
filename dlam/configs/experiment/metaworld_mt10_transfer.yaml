name: metaworld_mt10_transfer
kind: policy
title: "Policy transfer on MetaWorld MT10 with matched cameras: action-only, LAM, ALAM and DLAM"
description: >-
  The transfer comparison of the matched-camera MT10 benchmark: the action-only policy and the
  joint policies whose extra targets are the latent means of the frozen lam, alam and dlam
  encoders of the experiment above (training seed 0, one encoder per variant for every policy
  seed), all trained on the same data (the twenty clean demonstrations per MT10 task of the
  action-only baseline, through the ALAM env preset, corner2 and gripperPOV, 64 px), with the same
  steps and evaluated on the same episodes (ALAM protocol, twenty per task) as that baseline,
  policy seeds 0, 1 and 2; what differs between the rows is the policy. The labels are the
  posterior means over one frame (the paper's Eq. 14), each labelling recording its encoder's
  informativeness on both views at that gap. The action-only seeds 0 and 1 are the baseline's
  finished runs, linked after checking that their saved training and evaluation configs are
  those of this experiment. Made by `dlam-experiment metaworld_mt10_transfer`.
source: metaworld_mt10_transfer
encoder_benchmark: metaworld_mt10_encoders
vars:
  output: "runs/results/metaworld_mt10_transfer"
  pretrained: "runs/results/metaworld_mt10_encoders"
  baseline: "runs/results/metaworld_mt10_policy"
  data: "${vars.baseline}/data"
  steps: "6000"
run:
  output: "${vars.output}"
  env:
    MUJOCO_GL: "osmesa"
  run_info:
    steps: "${vars.steps}"
    seed: "{seeds}"
    policies: "{policies}"
    pretrained: "${vars.pretrained}"
    encoder_seed: "{encoder_seed}"
    data: "${vars.data}"
    reuse: "{policy_links}"
    train_policy: "{policy_train}"
    evaluate_policy: "{policy_evaluate}"
  seeds: [0, 1, 2]
  policies: [action_only, lam, alam, dlam]
  pretrained: "${vars.pretrained}"
  encoder_seed: 0
  policy_data: "${vars.data}"
  policy_links:
    seed0/action_only: "${vars.baseline}/seed0/action_only"
    seed1/action_only: "${vars.baseline}/seed1/action_only"
  policy_train: ["data_path=${vars.data}", "split=null", "trainer.steps=${vars.steps}",
    "trainer.batch_size=32", "optim.warmup_steps=100"]
  policy_evaluate: ["protocol=alam", "suite=mt10", "episodes_per_task=20"]
