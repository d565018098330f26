# Preset: the synthetic panning benchmark (procedural video, no collection).
#   python -m dlam.recipes.pretrain preset=synthetic_pan model=dlam
#   python -m dlam.recipes.evaluate preset=synthetic_pan checkpoint=runs/pretrain/dlam-seed0
# `preset=NAME` expands into the overrides listed below for the recipe it is given to (before any
# override written after it, which wins); see dlam.configs.presets.
title: "Synthetic panning video with a known displacement"
description: >-
  A camera pans over a random texture with a per-episode velocity, so every transition has a
  ground-truth displacement that composes additively and reverses by negation. At the CPU model
  size and 600 steps every variant's latent is used. The experiment `synthetic` ran these settings.
departures: ["model_size.fusion=early"]
experiment: synthetic
recipes:
  pretrain: ["data=synthetic", "data.video=translation", "data.gap=4", "model_size.fusion=early",
    "trainer.steps=600", "trainer.batch_size=16", "optim.lr=1e-3", "optim.warmup_steps=40"]
  evaluate: ["synthetic=true", "synthetic_data.video=translation", "gap=4", "num_windows=128"]
