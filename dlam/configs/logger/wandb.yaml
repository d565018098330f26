# TorchRL WandbLogger (needs `pip install wandb`); mode=offline works without network.
backend: wandb
exp_name: ${model.variant}-seed${trainer.seed}
project: dlam
entity: null
mode: offline
