name: libero_object_encoders
kind: pretrain
title: "Encoders for the LIBERO-Object transfer comparison: the candidate protocol on both policy views"
description: >-
  The encoders whose latent means label the LIBERO-Object transfer comparison's policies,
  pretrained on the views those policies see, rendered as they are rendered: noisy-expert video of
  the ten LIBERO-Object tasks (ten episodes per task from placements LIBERO samples with another
  collection seed than the demonstrations', `data.seed=11`), the pick-and-place expert's
  position actions perturbed by Gaussian noise of std 0.1 held for 10 steps (0.5 cm per step, the
  displacement of the MetaWorld protocol's 0.5 at MetaWorld's 1 cm per unit action; OSC_POSE moves
  5 cm per unit; rotation and gripper unperturbed), collected through the openpi evaluation's
  render preset (`data.env_preset=openpi`: shadows and reflections on, rendered at 256 px) with
  the agent view and the wrist camera, 64 px; lam, alam and dlam pretrained with the candidate
  protocol's settings (the `metaworld_wrist` preset's pretraining: early fusion, the decoder
  reading the means at unit scale, scale-invariant relations at a fifth of the paper's weights,
  3000 steps) on both views, training seeds 0, 1 and 2 (seed s labels the transfer comparison's
  policy seed s). The comparison below is on the agent view; the same comparison on the wrist
  camera is the printout `compare_robot0_eye_in_hand.txt` of the run's folder. Departures from
  the preset: LIBERO video, both views, noise on the position actions only. Not yet run; on 2
  cores of an AVX2 CPU, estimated: the video about 1.5 hours at one thread (a probe of two noisy
  episodes, 408 steps, took 108 s of CPU on an AMD EPYC: about 0.25 s per step with both cameras;
  the collection resumes where it stopped), then per seed about two hours of pretraining (lam
  and alam side by side at one thread, then dlam at two threads: --only collect lam alam --jobs
  2, then --only dlam compare --threads 2; from the MetaWorld candidate-protocol runs). Made by
  `dlam-experiment libero_object_encoders`.
comparison: true
vars:
  output: "runs/results/libero_object_encoders"
  data: "${vars.output}/data"
  suite: "libero_object"
run:
  output: "${vars.output}"
  env:
    MUJOCO_GL: "osmesa"
  run_info:
    suite: "${vars.suite}"
    steps: "3000"
    seeds: "{seeds}"
    variants: "{variants}"
    collect: "{collect}"
    pretrain: "{pretrain}"
    evaluate: "{compare}"
  collect: ["data=libero", "data.path=${vars.data}", "data.suite=${vars.suite}",
    "data.episodes_per_task=10", "data.init_states=sampled", "data.seed=11",
    "data.env_preset=openpi", "data.render_size=256", "data.cameras=[agentview,robot0_eye_in_hand]",
    "data.resolution=64", "data.heldout_fraction=0.1", "data.action_noise_std=[0.1,0.1,0.1,0,0,0,0]",
    "data.action_noise_hold_steps=10"]
  pretrain: ["data=libero", "data.path=${vars.data}", "sampler.gaps=10",
    "model_size.fusion=early", "trainer.steps=3000", "trainer.batch_size=16", "optim.lr=1e-3",
    "optim.warmup_steps=40", "model.scale_invariant_relations=true",
    "model_size.decoder_latent_norm=true", "model.comp_coef=0.01", "model.rev_coef=0.01"]
  variants: [lam, alam, dlam]
  seeds: [0, 1, 2]
  compare: ["data_path=${vars.data}", "camera=agentview", "gap=10", "num_windows=128",
    "precision=auto"]
  compare_options: ["plots={first_seed}"]
  printouts:
    compare_robot0_eye_in_hand: >-
      dlam.recipes.compare
      checkpoints=[${vars.output}/seed0/lam,${vars.output}/seed0/alam,${vars.output}/seed0/dlam]
      names=[lam,alam,dlam] data_path=${vars.data} camera=robot0_eye_in_hand gap=10
      num_windows=128 precision=auto plots=false
      output_dir=${vars.output}/seed0/compare_robot0_eye_in_hand
