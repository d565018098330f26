"""dlam.envs."""
