"""dlam: distributional latent actions with temporal constraints, built from TorchRL parts."""

__version__ = "0.1.0"
