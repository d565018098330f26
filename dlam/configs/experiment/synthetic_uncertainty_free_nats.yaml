name: synthetic_uncertainty_free_nats
kind: pretrain
title: "What lets σ and ρ move: the free-nats value"
description: >-
  dlam on the pixel-noise video of the known-uncertainty benchmark above (same data, protocol,
  budget and held-out windows), with the paper's free-nats floor on the summed KL of a sample at
  a quarter of its default value (`model.free_nats=0.25`) and at four times it
  (`model.free_nats=4.0`), each against the default (`default`: 1 nat, the benchmark's own dlam
  run, linked after its saved config is checked; seed 0's is a rerun of the benchmark's seed-0
  dlam command, made in this experiment's session because the first run's folder was gone). A lower floor lets the KL's gradient reach the
  log-variances sooner; a higher one leaves the posterior more room to move away from N(0, I)
  before the KL pushes back. Otherwise the equations of the paper. The variance block of each
  metrics.json reports σ, ρ, σ's rank correlation with the known noise level
  (`true_uncertainty_spearman`) and with the displacement (`sigma_displacement_spearman`). The
  placement of the floor, λ_ℓ, the log-variance init and ρ's rate are the study above. Made by
  `dlam-experiment synthetic_uncertainty_free_nats`.
comparison: false
vars:
  output: "runs/results/synthetic_uncertainty_free_nats"
run:
  output: "${vars.output}"
  run_info:
    steps: "600"
    seeds: "{seeds}"
    runs: "{runs}"
    reuse: "{links}"
    pretrain: "{pretrain}"
    evaluate: "{compare}"
  pretrain: ["data=synthetic_uncertainty", "data.video=pixel_noise_translation",
    "data.noise_levels=[0.0,0.05,0.1,0.2]", "data.gap=4", "model_size.fusion=early",
    "trainer.steps=600", "trainer.batch_size=16", "optim.lr=1e-3", "optim.warmup_steps=40"]
  runs:
    default: {variant: dlam}
    free_nats_0p25: {variant: dlam, overrides: ["model.free_nats=0.25"]}
    free_nats_4: {variant: dlam, overrides: ["model.free_nats=4.0"]}
  run_overrides: ["trainer.checkpoint_every=200"]
  seeds: [0, 1]
  links:
    seed0/default: "runs/results/synthetic_uncertainty/seed0/dlam"
    seed1/default: "runs/results/synthetic_uncertainty/seed1/dlam"
  compare: ["synthetic=true", "synthetic_data.video=pixel_noise_translation",
    "synthetic_data.noise_levels=[0.0,0.05,0.1,0.2]", "synthetic_data.num_episodes=64", "gap=4",
    "num_windows=128", "precision=auto"]
  compare_options: ["plots={first_seed}", "per_model_reports={first_seed}"]
