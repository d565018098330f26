name: metaworld_gripper_noisy_probes
kind: pretrain
title: "Noisy-expert probes: DLAM's prior, the decoder reading the means at unit scale, seeds"
description: >-
  On the noisy-expert wrist-camera video above, against its lam and dlam runs (linked), all dlam
  runs with scale-invariant relations, 1500 steps unless named: dlam with training seed 1; dlam with
  its KL prior switched off (`model.prior_coef=0`); dlam with `model_size.decoder_latent_norm=true`
  (a departure: the decoder divides the means by one scalar, their root mean square over the batch
  in training and a running average of it in evaluation, so that the scale to which the KL prior
  shrinks them does not set how strongly the decoder can use them; z = 0 still decodes as z = 0)
  with training seeds 0, 1 and 2, at 3000 steps, and with the composition and reversal weights
  ramped in over the first 750 steps (`model.relation_warmup_steps=750`). Made by `ROUND=3
  scripts/results/wrist_probes.sh`.
comparison: false
script: scripts/results/wrist_probes.sh
environment:
  ROUND: "3"
