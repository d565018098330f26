# Paper: AdamW, lr 1e-4, weight decay 1e-4; linear warm-up then cosine decay to min_lr_ratio * lr.
lr: 1.0e-4
weight_decay: 1.0e-4
betas: [0.9, 0.999]
eps: 1.0e-8
# Also decay biases, norm gains and scalars such as the composition loss's rho_raw.
decay_1d: false
# Departure from the paper when not 1: the composition's rho_raw in a param group of its own at
# lr * rho_lr_scale (the schedule scales it with the others; refused for variants without rho).
rho_lr_scale: 1.0
warmup_steps: 1000
schedule: cosine  # cosine | constant
min_lr_ratio: 0.0
