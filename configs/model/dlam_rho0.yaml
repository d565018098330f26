# Gaussian posteriors, normalized composition with rho fixed to 0, reversal, KL prior.
variant: dlam_rho0
rec_coef: 1.0
prior_coef: 0.005
free_nats: 1.0
free_nats_mode: total
comp_coef: 0.05
rev_coef: 0.05
lambda_log_var: 0.1
