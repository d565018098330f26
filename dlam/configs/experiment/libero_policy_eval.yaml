name: libero_policy_eval
kind: policy
title: "Policy transfer on LIBERO-Object"
description: >-
  Flow-matching policies trained on the LIBERO-Object demonstrations of the benchmark above
  (sampled placements, so the evaluation's fixed init states are unseen; same data, steps and
  seed), the joint ones with the latent means of its frozen encoders as extra targets, evaluated
  with the openpi protocol's reduced trials; only actions are executed. Goal and Long have no
  scripted expert, so no demonstrations and no evaluation. Made by `dlam-experiment
  libero_policy`.
source: libero_policy/policies
encoder_benchmark: libero_policy
made_by: libero_policy
