"""dlam.eval."""
