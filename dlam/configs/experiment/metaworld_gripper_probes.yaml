name: metaworld_gripper_probes
kind: pretrain
title: "Wrist-camera protocol probes: budget, source masking, learning rate, the prior"
description: >-
  One knob at a time on the wrist-camera video, everything else as in the scale-invariant probe
  above, all compared on the same held-out windows: dlam with `model.scale_invariant_relations=true`
  at 1500 steps (that probe's run, linked, and runs with training seeds 1 and 2), 3000 and 6000
  steps (the learning-rate schedule spans each run), at 1500 steps with half the decoder's source
  tokens masked in training (`model_size.decoder_source_mask_ratio=0.5`), with twice the learning
  rate and with the prior ramped in over the first 750 steps (`model.prior_warmup_steps=750`, KL
  annealing, a departure); dlam_no_relations at 1500 steps (the wrist-camera probe's run, linked),
  with the KL prior switched off (`model.prior_coef=0`), which asks whether the prior is what
  collapses it, and with the prior ramped in the same way. Made by
  `scripts/results/wrist_probes.sh`; the 3000-step, masked and learning-rate runs were made first by
  `scripts/protocol_probe.sh` with the same overrides and moved in. The masked run was paused while
  the chunk-latency benchmark ran, so it has no cost row; the others ran next to one other job,
  except the linked 1500-step dlam run, which shared the two cores with several.
comparison: false
script: scripts/results/wrist_probes.sh
