name: metaworld_uncertainty_study
kind: pretrain
title: "What lets σ and ρ move on MetaWorld: the free-nats placement under the candidate protocol"
description: >-
  The free-nats placement of the synthetic σ study above, on the candidate protocol's data and
  settings (the `metaworld_wrist` preset: noisy-expert wrist-camera video of the MT50 tasks, two
  episodes per task, early fusion, the decoder reading the means at unit scale, scale-invariant
  relations at a fifth of the paper's weights, 3000 steps, the same 128 held-out windows): dlam
  with the paper's floor on the whole KL of a sample (`default`, the candidate protocol's own dlam
  run, pretrained again), the floor split over the K tokens (`model.free_nats_mode=per_token`, a
  departure: each token's KL floored at free_nats / K) and over the K·d dimensions
  (`model.free_nats_mode=per_dim`, a departure: each dimension's KL floored at free_nats / (K·d),
  so a dimension's log-variance gets the KL's gradient once its own share is passed). The
  placement is the knob with a mechanism: under the paper's floor the KL passes no gradient, and
  the decoder reads only the means, so nothing else asks σ to vary. Sized to run one seed inside
  one session on 2 cores (three runs of 70 to 80 minutes at one thread, two side by side); seed 1
  is its second seed, made in another session. Made by `dlam-experiment
  metaworld_uncertainty_study` (seed 0: `--seeds 0 --jobs 2`; seed 1: `--seeds 1 --jobs 2`, its
  third run given both cores, `--seeds 1 --only per_dim compare --threads 2`).
comparison: false
vars:
  output: "runs/results/metaworld_uncertainty_study"
  data: "runs/results/metaworld_gripper_noisy/data"
  camera: "gripperPOV"
run:
  output: "${vars.output}"
  env:
    MUJOCO_GL: "osmesa"
  run_info:
    steps: "3000"
    seeds: "{seeds}"
    runs: "{runs}"
    collect: "{collect}"
    pretrain: "{pretrain}"
    evaluate: "{compare}"
  collect: ["data.path=${vars.data}", "data.episodes_per_task=2", "data.max_episode_steps=150",
    "data.cameras=[${vars.camera}]", "data.heldout_fraction=0.1", "data.action_noise_std=0.5",
    "data.action_noise_hold_steps=10"]
  pretrain: ["data=metaworld", "data.path=${vars.data}", "sampler.gaps=10",
    "model_size.fusion=early", "trainer.steps=3000", "trainer.batch_size=16", "optim.lr=1e-3",
    "optim.warmup_steps=40", "model.scale_invariant_relations=true",
    "model_size.decoder_latent_norm=true", "model.comp_coef=0.01", "model.rev_coef=0.01"]
  runs:
    default: {variant: dlam}
    per_token: {variant: dlam, overrides: ["model.free_nats_mode=per_token"]}
    per_dim: {variant: dlam, overrides: ["model.free_nats_mode=per_dim"]}
  seeds: [0, 1]
  compare: ["data_path=${vars.data}", "camera=${vars.camera}", "gap=10", "num_windows=128",
    "precision=auto"]
  compare_options: ["plots={first_seed}", "per_model_reports={first_seed}"]
