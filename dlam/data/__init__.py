"""dlam.data."""
