# The pages of the results, besides docs/RESULTS.md (read by dlam.eval.results.load_pages):
# every experiment's section is on a page of its own, docs/results/<name>.md, except the
# experiments a page below gathers, whose sections it holds in document order (_document.yaml).
# A page: {title, intro (verbatim under the title), experiments}; each experiment on one page at
# most. The headline of RESULTS.md has one row per pretraining experiment with a page of its own.
appendix:
  title: "Appendix: the probe history"
  intro: >-
    The experiments that decided the protocol of the benchmark pages: the encoder's fusion, the
    wrist camera, the scale-invariant relation losses, the probes of budget, source masking,
    learning rate, the prior and the decoder's access to the latent, the noisy experts, the
    decoder reading the means at unit scale, the step budget, more training seeds and the
    relation weights. Each section is generated from its metrics files like the benchmark pages;
    the protocol notes of the results document say what each one decided.
  experiments:
    - protocol
    - metaworld_gripper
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
