name: synthetic
kind: pretrain
title: "Synthetic benchmark: panning video with a known displacement"
description: >-
  A camera pans over a random texture with a per-episode velocity
  (`dlam.data.make_translation_video`), so every transition has a ground-truth displacement that
  composes additively and reverses by negation. Made by `dlam-experiment synthetic`; held-out
  windows come from a video of another seed.
comparison: true
vars:
  output: "runs/results/synthetic"
run:
  output: "${vars.output}"
  run_info:
    steps: "600"
    seeds: "{seeds}"
    variants: "{variants}"
    pretrain: "{pretrain}"
    evaluate: "{compare}"
  pretrain: ["data=synthetic", "data.video=translation", "data.gap=4", "model_size.fusion=early",
    "trainer.steps=600", "trainer.batch_size=16", "optim.lr=1e-3", "optim.warmup_steps=40"]
  variants: [lam, alam, dlam_no_relations, dlam_mean_only, dlam_rho0, dlam]
  run_overrides: ["trainer.checkpoint_every=200"]
  seeds: [0, 1, 2]
  compare: ["synthetic=true", "synthetic_data.video=translation", "gap=4", "num_windows=128",
    "precision=auto"]
  compare_options: ["plots={first_seed}", "per_model_reports={first_seed}"]
