name: synthetic_scale_invariant
kind: pretrain
title: "Departure probe: scale-invariant relation losses on the synthetic benchmark"
description: >-
  `model.scale_invariant_relations=true` (a departure from the paper, off in the presets): the
  composition and reversal losses measure their mean error relative to the size of the means, so
  that shrinking the latent towards 0 no longer satisfies them. The variants with relation terms
  that the issue-7 acceptance names (alam, dlam), seed 0, otherwise the synthetic benchmark's exact
  protocol and budget; compare with seed 0 of the synthetic tables. Made by `VARIANTS="alam dlam"
  SEEDS=0 EXTRA=model.scale_invariant_relations=true OUT=runs/results/synthetic_scale_invariant
  scripts/results/synthetic.sh`.
comparison: true
script: scripts/results/synthetic.sh
environment:
  VARIANTS: "alam dlam"
  SEEDS: "0"
  EXTRA: "model.scale_invariant_relations=true"
  OUT: "runs/results/synthetic_scale_invariant"
