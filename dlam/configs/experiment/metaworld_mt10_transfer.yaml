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
  with the label (what the label adds to what the policy sees). A seed is about five hours of two
  AVX2 cores in fp32 (AMD EPYC, one thread per run: the encoders' and the baseline's collections
  11 and 26 min, the three encoders 70 to 88 min each, the labellings 7 to 9 min each, the four
  trainings 24 to 49 min and the four evaluations 17 to 30 min with two workers), so it takes two
  sessions, the second needing the run folders of the first: in the first, both collections
  (each experiment with --only collect), seed s of the encoders above (--seeds s --only pretrain
  compare --jobs 2, the gripperPOV printout being seed 0's) and this experiment's action-only
  policy, which reads no encoder (--seeds s --only action_only); in the second the rest of this
  experiment (--seeds s --jobs 2 packs the labellings, trainings and evaluations on the two
  cores; a labelling refuses an encoder run that has not finished). The results' gather keeps
  the seeds of earlier sessions only when their settings, precision and training data (the
  dataset's digest, recorded by every policy) are those of the seeds gathered now, and a paired
  comparison pools only the seeds that hold both of its policies. Made by `dlam-experiment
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
