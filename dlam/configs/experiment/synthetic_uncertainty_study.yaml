name: synthetic_uncertainty_study
kind: pretrain
title: "What lets σ and ρ move: the free-nats placement, λ_ℓ, the log-variance init, ρ's rate"
description: >-
  dlam on the pixel-noise video of the known-uncertainty benchmark above (same data, protocol,
  budget and held-out windows), one knob at a time, each its own run against the default
  (`default`, the paper's settings): the free-nats floor split over the K tokens
  (`model.free_nats_mode=per_token`, a departure: each token's KL floored at free_nats / K) or
  over the K·d dimensions (`model.free_nats_mode=per_dim`, a departure: each dimension's KL
  floored at free_nats / (K·d), so a dimension's log-variance gets the KL's gradient once its own
  share is passed); no floor (`model.free_nats=0`); the log-variance weight of the composition and
  reversal discrepancies at 1 instead of 0.1 (`model.lambda_log_var=1.0`); the untrained
  encoder's log-variance at −2 for every input instead of near 0
  (`model_size.log_var_init=-2`, a departure: the log-variance half of the encoder's output
  layer gets that bias and a zero weight); ρ's parameter at ten times the learning rate
  (`optim.rho_lr_scale=10`, a departure: its own AdamW group, scaled by the same schedule).
  Otherwise the equations of the paper. The variance block of each metrics.json reports σ, ρ,
  σ's rank correlation with the known noise level (`true_uncertainty_spearman`) and with the
  displacement (`sigma_displacement_spearman`). The default run is the benchmark's own dlam run
  (linked after its saved config is checked). Seed 0 and seed 1 were made in different sessions
  (the lines above the settings give each one's commit); seed 0's per_dim wall time includes the
  minutes it was paused (SIGSTOP) while the demo was timed. The free-nats value is the next
  experiment. Made by
  `dlam-experiment synthetic_uncertainty_study`.
comparison: false
vars:
  output: "runs/results/synthetic_uncertainty_study"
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
    per_dim: {variant: dlam, overrides: ["model.free_nats_mode=per_dim"]}
    no_floor: {variant: dlam, overrides: ["model.free_nats=0"]}
    lambda_log_var_1: {variant: dlam, overrides: ["model.lambda_log_var=1.0"]}
    log_var_init_m2: {variant: dlam, overrides: ["model_size.log_var_init=-2"]}
    rho_lr_x10: {variant: dlam, overrides: ["optim.rho_lr_scale=10"]}
    per_token: {variant: dlam, overrides: ["model.free_nats_mode=per_token"]}
  run_overrides: ["trainer.checkpoint_every=200"]
  seeds: [0, 1]
  links:
    seed0/default: "runs/results/synthetic_uncertainty/seed0/dlam"
    seed1/default: "runs/results/synthetic_uncertainty/seed1/dlam"
  compare: ["synthetic=true", "synthetic_data.video=pixel_noise_translation",
    "synthetic_data.noise_levels=[0.0,0.05,0.1,0.2]", "synthetic_data.num_episodes=64", "gap=4",
    "num_windows=128", "precision=auto"]
  compare_options: ["plots={first_seed}", "per_model_reports={first_seed}"]
