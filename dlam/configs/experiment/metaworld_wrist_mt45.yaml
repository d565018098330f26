name: metaworld_wrist_mt45
kind: pretrain
title: "The candidate protocol without five MT50 tasks: the six variants on the validation windows"
description: >-
  The candidate protocol (the `metaworld_wrist` preset's settings: noisy-expert wrist-camera
  video, two episodes per task, early fusion, the decoder reading the means at unit scale,
  scale-invariant relations at a fifth of the paper's weights, 3000 steps) on the MT50 tasks
  other than the five test tasks of MetaWorld's ML45 benchmark (bin-picking, box-close,
  hand-insert, door-lock and door-unlock, held out by that rule rather than by any look at
  results): the six variants, training seed 0, compared on 128 windows of the held-out tenth of
  the training tasks' episodes (the validation windows, as in every section above). The next
  section evaluates the same checkpoints once on the test split. Sized for one session on 2 cores
  of an AMX CPU (six 3000-step runs of about 23 minutes at one thread in bf16, two side by side);
  an AVX2 CPU needs about three times as long (the
  runs below: two sessions on an AMD EPYC, the cost table). Made by `dlam-experiment metaworld_wrist_mt45`.
comparison: true
vars:
  output: "runs/results/metaworld_wrist_mt45"
  data: "${vars.output}/data"
  camera: "gripperPOV"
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
  collect: ["data.path=${vars.data}", "data.tasks=[assembly,basketball,button-press-topdown,button-press-topdown-wall,button-press,button-press-wall,coffee-button,coffee-pull,coffee-push,dial-turn,disassemble,door-close,door-open,drawer-close,drawer-open,faucet-open,faucet-close,hammer,handle-press-side,handle-press,handle-pull-side,handle-pull,lever-pull,pick-place-wall,pick-out-of-hole,pick-place,plate-slide,plate-slide-side,plate-slide-back,plate-slide-back-side,peg-insert-side,peg-unplug-side,soccer,stick-push,stick-pull,push,push-wall,push-back,reach,reach-wall,shelf-place,sweep-into,sweep,window-open,window-close]",
    "data.episodes_per_task=2", "data.max_episode_steps=150", "data.cameras=[${vars.camera}]",
    "data.heldout_fraction=0.1", "data.action_noise_std=0.5", "data.action_noise_hold_steps=10"]
  pretrain: ["data=metaworld", "data.path=${vars.data}", "sampler.gaps=10",
    "model_size.fusion=early", "trainer.steps=3000", "trainer.batch_size=16", "optim.lr=1e-3",
    "optim.warmup_steps=40", "model.scale_invariant_relations=true",
    "model_size.decoder_latent_norm=true", "model.comp_coef=0.01", "model.rev_coef=0.01"]
  variants: [lam, alam, dlam_no_relations, dlam_mean_only, dlam_rho0, dlam]
  seeds: [0]
  compare: ["data_path=${vars.data}", "camera=${vars.camera}", "gap=10", "num_windows=128",
    "precision=auto"]
  compare_options: ["plots=true"]
