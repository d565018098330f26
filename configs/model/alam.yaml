# ALAM: deterministic latents, additive composition MSE(z_ac, z_ab + z_bc), reversal MSE(z_ab + z_ba, 0).
variant: alam
rec_coef: 1.0
comp_coef: 0.05
rev_coef: 0.05
