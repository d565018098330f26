name: synthetic_scale_invariant
kind: pretrain
title: "Departure probe: scale-invariant relation losses on the synthetic benchmark"
description: >-
  `model.scale_invariant_relations=true` (a departure from the paper, off in the presets): the
  composition and reversal losses measure their mean error relative to the size of the means, so
  that shrinking the latent towards 0 no longer satisfies them. The variants with relation terms
  that the latent-use criteria name (alam, dlam), seed 0, otherwise the synthetic benchmark's
  exact protocol and budget; compare with seed 0 of the synthetic tables. Made by `dlam-experiment
  synthetic_scale_invariant`.
comparison: true
vars:
  output: "runs/results/synthetic_scale_invariant"
run:
  output: "${vars.output}"
  run_info:
    steps: "600"
    seeds: "{seeds}"
    variants: "{variants}"
    pretrain: "{pretrain}"
    evaluate: "{compare}"
  pretrain: ["data=synthetic", "data.video=translation", "data.gap=4", "model_size.fusion=early",
    "trainer.steps=600", "trainer.batch_size=16", "optim.lr=1e-3", "optim.warmup_steps=40",
    "model.scale_invariant_relations=true"]
  variants: [alam, dlam]
  run_overrides: ["trainer.checkpoint_every=200"]
  seeds: [0, 1, 2]
  compare: ["synthetic=true", "synthetic_data.video=translation", "gap=4", "num_windows=128",
    "precision=auto"]
  compare_options: ["plots={first_seed}", "per_model_reports={first_seed}"]
