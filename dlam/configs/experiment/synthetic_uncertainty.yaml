name: synthetic_uncertainty
kind: pretrain
title: "Synthetic benchmark with a known transition uncertainty: does σ rank with it?"
description: >-
  The panning video of the synthetic benchmark with per-episode pixel noise: each episode draws a
  level s_e from {0, 0.05, 0.1, 0.2} (standard deviation in [0, 1] intensity units, dealt evenly
  over the episodes) and every frame of it gets Gaussian noise of that size
  (`dlam.data.synthetic.make_uncertain_translation_video`, `data.video=pixel_noise_translation`),
  so how precisely a frame pair shows its displacement is known per window. (The other video of
  that function, `jittered_translation`, spreads the motion itself around the episode's mean; a
  pair shows its own displacement exactly, so a pair encoder cannot see that level.) Held-out
  windows come from a video of another seed; the variance block of each metrics.json reports the
  Spearman rank correlation of the per-window σ with the known level
  (`true_uncertainty_spearman`), σ by level (`sigma_by_level`) and σ's rank correlation with the
  displacement length (`sigma_displacement_spearman`, a confound check). The three variants that
  learn a σ (the point variants and the fixed-σ one have none to rank); otherwise the synthetic
  benchmark's protocol and budget. Seed 0 and seed 1 were made in different sessions (the lines
  above the settings give each one's commit); seed 0's dlam_no_relations wall time includes the
  minutes it was paused (SIGSTOP) while the demo was timed. Made by `dlam-experiment synthetic_uncertainty`.
comparison: false
vars:
  output: "runs/results/synthetic_uncertainty"
run:
  output: "${vars.output}"
  run_info:
    steps: "600"
    seeds: "{seeds}"
    variants: "{variants}"
    pretrain: "{pretrain}"
    evaluate: "{compare}"
  pretrain: ["data=synthetic_uncertainty", "data.video=pixel_noise_translation",
    "data.noise_levels=[0.0,0.05,0.1,0.2]", "data.gap=4", "model_size.fusion=early",
    "trainer.steps=600", "trainer.batch_size=16", "optim.lr=1e-3", "optim.warmup_steps=40"]
  variants: [dlam_no_relations, dlam_rho0, dlam]
  run_overrides: ["trainer.checkpoint_every=200"]
  seeds: [0, 1]
  compare: ["synthetic=true", "synthetic_data.video=pixel_noise_translation",
    "synthetic_data.noise_levels=[0.0,0.05,0.1,0.2]", "synthetic_data.num_episodes=64", "gap=4",
    "num_windows=128", "precision=auto"]
  compare_options: ["plots={first_seed}", "per_model_reports={first_seed}"]
