name: libero_policy
kind: pretrain
title: "LIBERO-Object demonstrations from sampled placements"
description: >-
  The demonstrations of the LIBERO policy transfer below: the pick-and-place expert on all 10
  LIBERO-Object tasks, ten episodes per task, each from a placement LIBERO samples with the
  episode's seed (not one of the 50 evaluation init states), agent view at 64 px rendered as the
  openpi evaluation renders (256 px, shadows and reflections); frame gap k = 10, the paper's
  presets, held-out episodes. lam and dlam are pretrained on its video and their frozen encoders
  label the policies' latent targets. Made by `dlam-experiment libero_policy`.
comparison: true
vars:
  output: "runs/results/libero_policy"
  data: "${vars.output}/data"
  suite: "libero_object"
run:
  output: "${vars.output}"
  env:
    MUJOCO_GL: "osmesa"
  run_info:
    suite: "${vars.suite}"
    seed: "{seeds}"
    variants: "{variants}"
    policies: "{policies}"
    collect: "{collect}"
    pretrain: "{pretrain}"
    evaluate: "{compare}"
    train_policy: "{policy_train}"
    evaluate_policy: "{policy_evaluate}"
  collect: ["data=libero", "data.path=${vars.data}", "data.suite=${vars.suite}",
    "data.episodes_per_task=10", "data.init_states=sampled", "data.preset=openpi",
    "data.render_size=256", "data.cameras=[agentview]", "data.resolution=64",
    "data.heldout_fraction=0.1"]
  pretrain: ["data=libero", "data.path=${vars.data}", "sampler.gaps=10", "model_size.fusion=early",
    "trainer.steps=800", "trainer.batch_size=16", "optim.lr=1e-3", "optim.warmup_steps=40"]
  variants: [lam, dlam]
  seeds: [0]
  compare: ["data_path=${vars.data}", "camera=agentview", "gap=10", "num_windows=128",
    "precision=auto"]
  compare_options: ["plots=true"]
  policies: [action_only, lam, dlam]
  policy_data: "${vars.data}"
  policy_output: "${vars.output}/policies"
  policy_train: ["data_path=${vars.data}", "split=null", "trainer.steps=3000",
    "trainer.batch_size=32", "optim.warmup_steps=100", "policy.normalization=none"]
  policy_evaluate: ["benchmark=libero", "protocol=openpi", "suites=[${vars.suite}]",
    "trials=reduced"]
