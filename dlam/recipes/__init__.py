"""dlam.recipes."""
