"""dlam.modules."""
