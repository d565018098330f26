name: libero_object_transfer
kind: policy
title: "Policy transfer on LIBERO-Object with matched rendering: action-only, LAM, ALAM and DLAM"
description: >-
  The transfer comparison on LIBERO-Object: the pick-and-place expert's clean demonstrations, twenty
  per task from placements LIBERO samples with each episode's seed (so the evaluation's fixed init
  states are unseen), rendered as the openpi evaluation renders (`data.env_preset=openpi`:
  shadows and reflections on, 256 px, resized to 64 px), agent view and wrist camera; the
  action-only flow-matching policy and the joint policies whose extra targets are the latent means
  of the frozen lam, alam and dlam encoders of the experiment above (each policy seed labelled by
  the encoders of its own training seed), all trained on the same data with the same steps as the
  MT10 comparison's policies (6000, batch 32, actions, state and targets normalised per
  dimension) and evaluated with the openpi protocol's reduced trials (three per task, init states
  0-2; the evaluation refuses a render setting that differs from the demonstrations'), policy
  seeds 0, 1 and 2; what differs between the rows is the policy. The labels are the posterior
  means over one frame (the paper's Eq. 14), each labelling recording its encoder's
  informativeness on both views at that gap. Not yet run; on 2 cores of an AVX2 CPU, estimated:
  the demonstrations about two hours at one thread (about 0.25 s per step with both cameras, the
  expert needing 110-170 steps an episode; the collection resumes), then per seed, after the encoders, four
  policy trainings (about 24 min each at one thread, two side by side) and four evaluations of 30
  episodes (about 16 min each at two workers). `--only collect action_only` first checks that the
  action-only policy learns at this budget. Made by `dlam-experiment libero_object_transfer`.
source: libero_object_transfer
encoder_benchmark: libero_object_encoders
vars:
  output: "runs/results/libero_object_transfer"
  pretrained: "runs/results/libero_object_encoders"
  data: "${vars.output}/data"
  suite: "libero_object"
  steps: "6000"
run:
  output: "${vars.output}"
  env:
    MUJOCO_GL: "osmesa"
  run_info:
    suite: "${vars.suite}"
    steps: "${vars.steps}"
    seed: "{seeds}"
    policies: "{policies}"
    pretrained: "${vars.pretrained}"
    collect: "{collect}"
    train_policy: "{policy_train}"
    evaluate_policy: "{policy_evaluate}"
  collect: ["data=libero", "data.path=${vars.data}", "data.suite=${vars.suite}",
    "data.episodes_per_task=20", "data.init_states=sampled", "data.env_preset=openpi",
    "data.render_size=256", "data.cameras=[agentview,robot0_eye_in_hand]", "data.resolution=64",
    "data.heldout_fraction=0.1"]
  seeds: [0, 1, 2]
  policies: [action_only, lam, alam, dlam]
  pretrained: "${vars.pretrained}"
  policy_data: "${vars.data}"
  policy_train: ["data_path=${vars.data}", "split=null", "trainer.steps=${vars.steps}",
    "trainer.batch_size=32", "optim.warmup_steps=100"]
  policy_evaluate: ["benchmark=libero", "protocol=openpi", "suites=[${vars.suite}]",
    "trials=reduced"]
