name: protocol
kind: pretrain
title: "Protocol ablation: why the encoder fuses the two frames early"
description: >-
  The same synthetic runs (seed 0) against the same variants with the paper-style late fusion
  (each frame tokenized and encoded, queries attend over both), same budget. Made by
  `dlam-experiment protocol`.
comparison: false
vars:
  output: "runs/results/protocol"
  early: "runs/results/synthetic/seed0"
run:
  output: "${vars.output}"
  run_info:
    steps: "600"
    pretrain: "{pretrain}"
    evaluate: "{compare}"
    early_fusion_runs: "${vars.early}"
  pretrain: ["data=synthetic", "data.video=translation", "data.gap=4", "model_size.fusion=late",
    "trainer.steps=600", "trainer.batch_size=16", "optim.lr=1e-3", "optim.warmup_steps=40"]
  runs:
    dlam_no_relations_early: {path: "${vars.early}/dlam_no_relations"}
    dlam_no_relations_late: {variant: dlam_no_relations}
    dlam_early: {path: "${vars.early}/dlam"}
    dlam_late: {variant: dlam}
  run_overrides: ["trainer.checkpoint_every=200"]
  seeds: [0]
  compare: ["synthetic=true", "synthetic_data.video=translation", "gap=4", "num_windows=128",
    "precision=auto"]
  compare_options: ["plots=false", "per_model_reports=false"]
