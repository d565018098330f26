"""dlam.objectives."""
