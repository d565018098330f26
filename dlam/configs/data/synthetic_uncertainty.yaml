# The panning video with a known per-episode uncertainty level (dlam.data.synthetic
# make_uncertain_translation_video); the other keys are those of data/synthetic.
defaults:
  - synthetic
  - _self_

video: jittered_translation  # jittered_translation (per-frame motion jitter s_e, px/frame) |
                             # pixel_noise_translation (per-pixel noise of std s_e, [0, 1] units)
noise_levels: [0.0, 0.5, 1.0, 2.0]  # s_e, dealt evenly over the episodes; pixel noise: e.g.
                                    # [0.0, 0.05, 0.1, 0.2]
