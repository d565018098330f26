name: metaworld_gripper_probes2
kind: pretrain
title: "Wrist-camera probes: the decoder's access to the latent"
description: >-
  lam and dlam (with `model.scale_invariant_relations=true`) on the wrist-camera video at 1500
  steps, each with `model_size.decoder_latent_broadcast=true` (a departure: a linear map of all K·d
  means is added to every source token of the decoder, a path to the latent that does not wait for
  attention to learn to read the K latent tokens) and without it (the wrist-camera and
  scale-invariant probes' own runs, linked). Made by `ROUND=2 scripts/results/wrist_probes.sh`; the
  two broadcast runs were finished outside the script (its job was stopped while they trained), so
  their wall times run from their logs' first line to the end of the process.
comparison: false
script: scripts/results/wrist_probes.sh
environment:
  ROUND: "2"
