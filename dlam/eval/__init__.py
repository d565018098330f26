"""Evaluation: metrics, relation probes, span sweeps, plots."""

from dlam.eval.probes import length_aware_compose, symmetric_residual

__all__ = ["length_aware_compose", "symmetric_residual"]
