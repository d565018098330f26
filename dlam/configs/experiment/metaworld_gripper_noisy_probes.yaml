name: metaworld_gripper_noisy_probes
kind: pretrain
title: "Noisy-expert probes: DLAM's prior, the decoder reading the means at unit scale, seeds"
description: >-
  On the noisy-expert wrist-camera video above, against its lam and dlam runs (linked), all dlam
  runs with scale-invariant relations, 1500 steps unless named: dlam with training seed 1; dlam
  with its KL prior switched off (`model.prior_coef=0`); dlam with
  `model_size.decoder_latent_norm=true` (a departure: the decoder divides the means by one scalar,
  their root mean square over the batch in training and a running average of it in evaluation, so
  that the scale to which the KL prior shrinks them does not set how strongly the decoder can use
  them; z = 0 still decodes as z = 0) with training seeds 0, 1 and 2, at 3000 steps, and with the
  composition and reversal weights ramped in over the first 750 steps
  (`model.relation_warmup_steps=750`). Made by `dlam-experiment metaworld_gripper_noisy_probes`.
comparison: false
vars:
  output: "runs/results/metaworld_gripper_noisy_probes"
  data: "runs/results/metaworld_gripper_noisy/data"
  si: "model.scale_invariant_relations=true"
  norm: "model_size.decoder_latent_norm=true"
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
    lam:
      variant: lam
      overrides: ["trainer.steps=1500", "optim.lr=1e-3", "${vars.si}"]
    dlam:
      variant: dlam
      overrides: ["trainer.steps=1500", "optim.lr=1e-3", "${vars.si}"]
    dlam_seed1:
      variant: dlam
      overrides: ["trainer.steps=1500", "optim.lr=1e-3", "${vars.si}", "trainer.seed=1"]
    dlam_prior0:
      variant: dlam
      overrides: ["trainer.steps=1500", "optim.lr=1e-3", "${vars.si}", "model.prior_coef=0"]
    dlam_latent_norm:
      variant: dlam
      overrides: ["trainer.steps=1500", "optim.lr=1e-3", "${vars.si}", "${vars.norm}"]
    dlam_latent_norm_seed1:
      variant: dlam
      overrides: ["trainer.steps=1500", "optim.lr=1e-3", "${vars.si}", "${vars.norm}",
        "trainer.seed=1"]
    dlam_latent_norm_seed2:
      variant: dlam
      overrides: ["trainer.steps=1500", "optim.lr=1e-3", "${vars.si}", "${vars.norm}",
        "trainer.seed=2"]
    dlam_latent_norm_3000:
      variant: dlam
      overrides: ["trainer.steps=3000", "optim.lr=1e-3", "${vars.si}", "${vars.norm}"]
    dlam_latent_norm_relation_warmup:
      variant: dlam
      overrides: ["trainer.steps=1500", "optim.lr=1e-3", "${vars.si}", "${vars.norm}",
        "model.relation_warmup_steps=750"]
  seeds: [0]
  links:
    seed0/lam: "runs/results/metaworld_gripper_noisy/seed0/lam"
    seed0/dlam: "runs/results/metaworld_gripper_noisy/seed0/dlam"
  compare: ["data_path=${vars.data}", "camera=gripperPOV", "gap=10", "num_windows=128",
    "precision=auto"]
  compare_options: ["plots=false"]
