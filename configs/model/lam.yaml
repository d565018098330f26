# LAM baseline: deterministic latents, reconstruction only. VQ flavour: model_size.quantize=true.
variant: lam
rec_coef: 1.0
vq_coef: 1.0
