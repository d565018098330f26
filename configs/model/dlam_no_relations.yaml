# Gaussian posteriors with the KL prior, no composition or reversal.
variant: dlam_no_relations
rec_coef: 1.0
prior_coef: 0.005
free_nats: 1.0
free_nats_mode: total
