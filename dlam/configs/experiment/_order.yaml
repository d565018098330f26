# The document order of docs/RESULTS.md: the pretraining experiments, then the policy
# evaluations (each after the pretraining experiment whose encoders label its latents).
order:
  - synthetic
  - protocol
  - metaworld
  - metaworld_gripper
  - libero
  - libero_policy
  - synthetic_scale_invariant
  - metaworld_gripper_si
  - metaworld_gripper_probes
  - metaworld_gripper_probes2
  - metaworld_gripper_noisy
  - metaworld_gripper_noisy_probes
  - metaworld_gripper_noisy_norm
  - metaworld_gripper_noisy_norm_3000
  - metaworld_gripper_noisy_norm_3000_seeds
  - metaworld_gripper_noisy_norm_3000_rel001
  - metaworld_gripper_noisy_norm_3000_rel001_ablation
  - metaworld_gripper_candidate
  - policy
  - policy_mt50
  - libero_policy_eval
