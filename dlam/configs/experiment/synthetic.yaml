name: synthetic
kind: pretrain
title: "Synthetic benchmark: panning video with a known displacement"
description: >-
  A camera pans over a random texture with a per-episode velocity
  (`dlam.data.make_translation_video`), so every transition has a ground-truth displacement that
  composes additively and reverses by negation. Made by `scripts/results/synthetic.sh`; held-out
  windows come from a video of another seed.
comparison: true
script: scripts/results/synthetic.sh
