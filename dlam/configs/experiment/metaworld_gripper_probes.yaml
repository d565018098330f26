name: metaworld_gripper_probes
kind: pretrain
title: "Wrist-camera protocol probes: budget, source masking, learning rate, the prior"
description: >-
  One knob at a time on the wrist-camera video, everything else as in the scale-invariant probe
  above, all compared on the same held-out windows: dlam with
  `model.scale_invariant_relations=true` at 1500 steps (that probe's run, linked, and runs with
  training seeds 1 and 2), 3000 and 6000 steps (the learning-rate schedule spans each run), at
  1500 steps with half the decoder's source tokens masked in training
  (`model_size.decoder_source_mask_ratio=0.5`), with twice the learning rate and with the prior
  ramped in over the first 750 steps (`model.prior_warmup_steps=750`, KL annealing, a departure);
  dlam_no_relations at 1500 steps (the wrist-camera probe's run, linked), with the KL prior
  switched off (`model.prior_coef=0`), which asks whether the prior is what collapses it, and with
  the prior ramped in the same way. Made by `dlam-experiment metaworld_gripper_probes`; the
  3000-step, masked and learning-rate runs were made first by `scripts/protocol_probe.sh` with the
  same overrides and moved in. The masked run was paused while the chunk-latency benchmark ran, so
  it has no cost row; the others ran next to one other job, except the linked 1500-step dlam run,
  which shared the CPU with several.
comparison: false
vars:
  output: "runs/results/metaworld_gripper_probes"
  data: "runs/results/metaworld_gripper/data"
  si: "model.scale_invariant_relations=true"
run:
  output: "${vars.output}"
  env:
    MUJOCO_GL: "osmesa"
  run_info:
    seed: "{seeds}"
    probes: "{runs}"
    pretrain: "{pretrain}"
    evaluate: "{compare}"
  pretrain: ["data=metaworld", "data.path=${vars.data}", "sampler.gaps=10",
    "model_size.fusion=early", "trainer.batch_size=16", "optim.warmup_steps=40"]
  runs:
    dlam_1500:
      variant: dlam
      overrides: ["trainer.steps=1500", "optim.lr=1e-3", "${vars.si}"]
    dlam_1500_seed1:
      variant: dlam
      overrides: ["trainer.steps=1500", "optim.lr=1e-3", "${vars.si}", "trainer.seed=1"]
    dlam_1500_seed2:
      variant: dlam
      overrides: ["trainer.steps=1500", "optim.lr=1e-3", "${vars.si}", "trainer.seed=2"]
    dlam_3000:
      variant: dlam
      overrides: ["trainer.steps=3000", "optim.lr=1e-3", "${vars.si}"]
    dlam_6000:
      variant: dlam
      overrides: ["trainer.steps=6000", "optim.lr=1e-3", "${vars.si}"]
    dlam_mask50:
      variant: dlam
      overrides: ["trainer.steps=1500", "optim.lr=1e-3", "${vars.si}",
        "model_size.decoder_source_mask_ratio=0.5"]
    dlam_lr2e-3:
      variant: dlam
      overrides: ["trainer.steps=1500", "optim.lr=2e-3", "${vars.si}"]
    dlam_prior_warmup:
      variant: dlam
      overrides: ["trainer.steps=1500", "optim.lr=1e-3", "${vars.si}",
        "model.prior_warmup_steps=750"]
    dlam_no_relations_1500:
      variant: dlam_no_relations
      overrides: ["trainer.steps=1500", "optim.lr=1e-3"]
    dlam_no_relations_prior0:
      variant: dlam_no_relations
      overrides: ["trainer.steps=1500", "optim.lr=1e-3", "model.prior_coef=0"]
    dlam_no_relations_prior_warmup:
      variant: dlam_no_relations
      overrides: ["trainer.steps=1500", "optim.lr=1e-3", "model.prior_warmup_steps=750"]
  seeds: [0]
  links:
    seed0/dlam_1500: "runs/results/metaworld_gripper_si/seed0/dlam"
    seed0/dlam_no_relations_1500: "runs/results/metaworld_gripper/seed0/dlam_no_relations"
  compare: ["data_path=${vars.data}", "camera=gripperPOV", "gap=10", "num_windows=128",
    "precision=auto"]
  compare_options: ["plots=false"]
