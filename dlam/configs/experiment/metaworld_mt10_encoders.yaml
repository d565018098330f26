name: metaworld_mt10_encoders
kind: pretrain
title: "Encoders for the MT10 transfer comparison: the candidate protocol on both policy views"
description: >-
  The encoders whose latent means label the MT10 transfer comparison's policies, pretrained on
  the views those policies see and at their camera poses: noisy-expert video of the MT50 tasks
  (two episodes per task, 150 steps, actions perturbed by Gaussian noise of std 0.5 held for 10
  steps) collected through the ALAM protocol's env preset (`data.env_preset=alam`: corner2 moved
  to the release's position) with corner2 and the wrist camera (gripperPOV), 64 px; lam, alam and
  dlam pretrained with the candidate protocol's settings (the `metaworld_wrist` preset: early
  fusion, the decoder reading the means at unit scale, scale-invariant relations at a fifth of
  the paper's weights, 3000 steps) on both views (each triplet from either camera, so each view
  has about half the steps of the preset's one-view runs), training seeds 0, 1 and 2 (seed s labels
  the transfer comparison's policy seed s; one seed per session). The comparison below
  is on corner2, the view the candidate protocol's encoders never saw; the same comparison on
  gripperPOV is the printout `compare_gripperPOV.txt` of the run's folder, and every labelling of
  the transfer comparison records each view's informativeness at the label gap. Departure from
  the preset: both views at the ALAM corner2 pose. Made by `dlam-experiment
  metaworld_mt10_encoders`.
comparison: true
vars:
  output: "runs/results/metaworld_mt10_encoders"
  data: "${vars.output}/data"
run:
  output: "${vars.output}"
  env:
    MUJOCO_GL: "osmesa"
  run_info:
    steps: "3000"
    seeds: "{seeds}"
    variants: "{variants}"
    collect: "{collect}"
    pretrain: "{pretrain}"
    evaluate: "{compare}"
  collect: ["data.path=${vars.data}", "data.env_preset=alam", "data.episodes_per_task=2",
    "data.max_episode_steps=150", "data.cameras=[corner2,gripperPOV]", "data.heldout_fraction=0.1",
    "data.action_noise_std=0.5", "data.action_noise_hold_steps=10"]
  pretrain: ["data=metaworld", "data.path=${vars.data}", "sampler.gaps=10",
    "model_size.fusion=early", "trainer.steps=3000", "trainer.batch_size=16", "optim.lr=1e-3",
    "optim.warmup_steps=40", "model.scale_invariant_relations=true",
    "model_size.decoder_latent_norm=true", "model.comp_coef=0.01", "model.rev_coef=0.01"]
  variants: [lam, alam, dlam]
  seeds: [0, 1, 2]
  compare: ["data_path=${vars.data}", "camera=corner2", "gap=10", "num_windows=128",
    "precision=auto"]
  compare_options: ["plots={first_seed}"]
  printouts:
    compare_gripperPOV: >-
      dlam.recipes.compare
      checkpoints=[${vars.output}/seed0/lam,${vars.output}/seed0/alam,${vars.output}/seed0/dlam]
      names=[lam,alam,dlam] data_path=${vars.data} camera=gripperPOV gap=10 num_windows=128
      precision=auto plots=false output_dir=${vars.output}/seed0/compare_gripperPOV
