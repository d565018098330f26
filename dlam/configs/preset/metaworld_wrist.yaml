# Preset: the candidate MetaWorld protocol (wrist camera, experts with held action noise).
#   python -m dlam.recipes.collect preset=metaworld_wrist
#   python -m dlam.recipes.pretrain preset=metaworld_wrist model=dlam
#   python -m dlam.recipes.evaluate preset=metaworld_wrist checkpoint=runs/pretrain/dlam-seed0
# `preset=NAME` expands into the overrides listed below for the recipe it is given to (before any
# override written after it, which wins); see dlam.configs.presets.
title: "MetaWorld MT50 through the wrist camera, experts with held action noise"
description: >-
  Two scripted-expert episodes per MT50 task seen through the gripper camera (gripperPOV, 64 px),
  the experts' actions perturbed by Gaussian noise held for 10 steps so that the motion over a
  frame gap does not follow from the source frame; the encoder fuses the frame pair early, the
  decoder reads the means at unit scale, the relation errors are taken relative to the size of
  the means with a fifth of the paper's relation weights. The setting in which every variant's
  latent is used at 3000 steps on a CPU. The experiment `metaworld_gripper_candidate`
  ran these settings.
departures: ["model_size.fusion=early", "model_size.decoder_latent_norm=true",
  "model.scale_invariant_relations=true", "model.comp_coef=0.01", "model.rev_coef=0.01",
  "data.action_noise_std=0.5 (data: noisy experts)"]
experiment: metaworld_gripper_candidate
recipes:
  collect: ["data=metaworld", "data.path=data/metaworld_wrist", "data.episodes_per_task=2",
    "data.max_episode_steps=150", "data.cameras=[gripperPOV]", "data.heldout_fraction=0.1",
    "data.action_noise_std=0.5", "data.action_noise_hold_steps=10"]
  pretrain: ["data=metaworld", "data.path=data/metaworld_wrist", "sampler.gaps=10",
    "model_size.fusion=early", "trainer.steps=3000", "trainer.batch_size=16", "optim.lr=1e-3",
    "optim.warmup_steps=40", "model.scale_invariant_relations=true",
    "model_size.decoder_latent_norm=true", "model.comp_coef=0.01", "model.rev_coef=0.01"]
  evaluate: ["data_path=data/metaworld_wrist", "camera=gripperPOV", "gap=10", "num_windows=128"]
