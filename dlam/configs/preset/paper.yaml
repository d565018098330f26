# Preset: the paper's method as specified, on third-person MetaWorld video at the CPU model size.
#   python -m dlam.recipes.collect preset=paper
#   python -m dlam.recipes.pretrain preset=paper model=dlam
#   python -m dlam.recipes.evaluate preset=paper checkpoint=runs/pretrain/dlam-seed0
# `preset=NAME` expands into the overrides listed below for the recipe it is given to (before any
# override written after it, which wins); see dlam.configs.presets.
title: "The paper's settings on MetaWorld MT50 (corner2 camera)"
description: >-
  Every option at the paper's value: late fusion of the two frames, the decoder reading the raw
  means, the paper's loss weights and free nats, frame gap k = 10; scripted-expert video of the
  MT50 tasks from the corner2 camera at 64 px. Only the scale departs (a 3.75 M parameter model,
  a few thousand steps on a CPU; the paper trains a ViT-B-sized model on far more video); at this
  scale the latent collapses, and the evaluation says so (the experiment `metaworld` ran this
  video with early fusion at 800 steps).
departures: []
experiment: null
recipes:
  collect: ["data=metaworld", "data.path=data/metaworld_corner2", "data.episodes_per_task=2",
    "data.max_episode_steps=150", "data.cameras=[corner2]", "data.heldout_fraction=0.1"]
  pretrain: ["data=metaworld", "data.path=data/metaworld_corner2", "sampler.gaps=10",
    "trainer.steps=3000", "trainer.batch_size=16"]
  evaluate: ["data_path=data/metaworld_corner2", "camera=corner2", "gap=10", "num_windows=128"]
