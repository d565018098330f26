# Paper: AdamW, lr 1e-4, weight decay 1e-4; linear warm-up then cosine decay to min_lr_ratio * lr.
lr: 1.0e-4
weight_decay: 1.0e-4
betas: [0.9, 0.999]
eps: 1.0e-8
# Also decay biases, norm gains and scalars such as the composition loss's rho_raw.
decay_1d: false
warmup_steps: 1000
schedule: cosine  # cosine | constant
min_lr_ratio: 0.0
