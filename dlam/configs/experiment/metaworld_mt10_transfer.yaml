name: metaworld_mt10_transfer
kind: policy
title: "Policy transfer on MetaWorld MT10 with matched cameras: action-only, LAM, ALAM and DLAM"
description: >-
  The transfer comparison of the matched-camera MT10 benchmark: the action-only policy and the
  joint policies whose extra targets are the latent means of the frozen lam, alam and dlam
  encoders of the experiment above (each policy seed labelled by the encoders of its own training
  seed), all trained on the same data (the twenty clean demonstrations per MT10 task of the
  action-only baseline, through the ALAM env preset, corner2 and gripperPOV, 64 px), with the same
  steps and evaluated on the same episodes (ALAM protocol, twenty per task) as that baseline,
  policy seeds 0, 1 and 2; what differs between the rows is the policy. The labels are the
  posterior means over ten frames, the gap the encoders were trained and measured at (a departure
  from the paper's Eq. 14, which pairs consecutive frames: labelled over one frame, seed 0's alam
  encoder was collapsed on both views by the labelling's own measurement and lam's latent barely
  specific to its pair), each labelling recording its encoder's informativeness on both views at
  that gap. The printout `label_probe` asks what the decode gaps cannot where the labelled pairs
  barely move (a clean demonstration's frames ten steps apart are closer to each other than any
  decoder's reconstruction of one from the other): how much of the summed action between a
  pair's frames a ridge probe reads from its label on held-out episodes, beside the same probe
  from the 8×8-pooled source frame, from the pooled frame difference and from the source frame
  with the label (what the label adds to what the policy sees). One seed is about 2.5 hours on 2 cores of an AMX
  CPU (estimated from the bf16 encoder runs and the baseline's policy runs; the encoders alone
  take longer on an AVX2 CPU), so each session makes one seed s: the baseline's collection (its
  experiment with --only collect), seed s of the encoders above (--seeds s --jobs 2; for a seed
  other than 0 with --only collect pretrain compare, the gripperPOV printout being seed 0's), this
  experiment with --seeds s --jobs 2, then the results' gather, which keeps the seeds of earlier
  sessions only when their settings, precision and training data (the dataset's digest, recorded
  by every policy) are those of the seeds gathered now. On an AVX2 CPU a seed takes two sessions,
  the second needing the run folders of the first: the encoders in one (--seeds s --only collect
  lam alam --jobs 2, then --seeds s --only dlam compare --threads 2, about 2.2 hours), the
  baseline's collection and this experiment in the next. Made by `dlam-experiment
  metaworld_mt10_transfer`.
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
    data: "${vars.data}"
    label: "{policy_label}"
    train_policy: "{policy_train}"
    evaluate_policy: "{policy_evaluate}"
  seeds: [0, 1, 2]
  policies: [action_only, lam, alam, dlam]
  pretrained: "${vars.pretrained}"
  policy_data: "${vars.data}"
  policy_label: ["gap=10"]
  policy_train: ["data_path=${vars.data}", "split=null", "trainer.steps=${vars.steps}",
    "trainer.batch_size=32", "optim.warmup_steps=100"]
  policy_evaluate: ["protocol=alam", "suite=mt10", "episodes_per_task=20"]
  printouts:
    label_probe: "dlam.eval.label_probe ${vars.output}/labels"
