# DLAM (paper defaults): Gaussian posteriors, normalized composition with learned rho, reversal, KL prior.
variant: dlam
rec_coef: 1.0
prior_coef: 0.005
free_nats: 1.0
free_nats_mode: total  # total (paper) | per_token | per_dim (departures: the floor split over K or K*d)
comp_coef: 0.05
rev_coef: 0.05
lambda_log_var: 0.1
rho_max: 0.9
# Departures from the paper, off by default (for runs whose latent otherwise goes unused):
relation_warmup_steps: 0     # ramp comp/rev weights from 0 over this many steps
prior_warmup_steps: 0        # ramp the prior weight from 0 (KL annealing)
rec_change_weight: 0.0       # extra weight on pixels that change between source and target
rec_change_threshold: 0.05
scale_invariant_relations: false  # comp/rev errors relative to |mu| (shrinking does not satisfy them)
