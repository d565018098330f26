name: metaworld_gripper_probes2
kind: pretrain
title: "Wrist-camera probes: the decoder's access to the latent"
description: >-
  lam and dlam (with `model.scale_invariant_relations=true`) on the wrist-camera video at 1500
  steps, each with `model_size.decoder_latent_broadcast=true` (a departure: a linear map of all
  K·d means is added to every source token of the decoder, a path to the latent that does not wait
  for attention to learn to read the K latent tokens) and without it (the wrist-camera and
  scale-invariant probes' own runs, linked). Made by `dlam-experiment metaworld_gripper_probes2`;
  the two broadcast runs were finished outside the runner (its job was stopped while they
  trained), so their wall times run from their logs' first line to the end of the process.
comparison: false
vars:
  output: "runs/results/metaworld_gripper_probes2"
  data: "runs/results/metaworld_gripper/data"
  si: "model.scale_invariant_relations=true"
  broadcast: "model_size.decoder_latent_broadcast=true"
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
    lam_1500:
      variant: lam
      overrides: ["trainer.steps=1500", "optim.lr=1e-3"]
    lam_broadcast:
      variant: lam
      overrides: ["trainer.steps=1500", "optim.lr=1e-3", "${vars.broadcast}"]
    dlam_1500:
      variant: dlam
      overrides: ["trainer.steps=1500", "optim.lr=1e-3", "${vars.si}"]
    dlam_broadcast:
      variant: dlam
      overrides: ["trainer.steps=1500", "optim.lr=1e-3", "${vars.si}", "${vars.broadcast}"]
  seeds: [0]
  links:
    seed0/lam_1500: "runs/results/metaworld_gripper/seed0/lam"
    seed0/dlam_1500: "runs/results/metaworld_gripper_si/seed0/dlam"
  compare: ["data_path=${vars.data}", "camera=gripperPOV", "gap=10", "num_windows=128",
    "precision=auto"]
  compare_options: ["plots=false"]
