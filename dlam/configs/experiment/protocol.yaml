name: protocol
kind: pretrain
title: "Protocol ablation: why the encoder fuses the two frames early"
description: >-
  The same synthetic runs (seed 0) against the same variants with the paper-style late fusion (each
  frame tokenized and encoded, queries attend over both), same budget. Made by
  `scripts/results/protocol.sh`.
comparison: false
script: scripts/results/protocol.sh
