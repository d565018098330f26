"""TorchRL loss modules of the pretraining objective (DESIGN §4)."""

from dlam.objectives.common import check_finite_losses, posterior_discrepancy
from dlam.objectives.composition import CompositionLoss
from dlam.objectives.dlam_loss import DLAMLoss
from dlam.objectives.flow_matching import (
    FlowMatchingLoss,
    euler_integrate,
    flow_interpolate,
    flow_target_velocity,
    masked_flow_error,
    sample_flow_time,
)
from dlam.objectives.prior import PriorLoss, gaussian_kl
from dlam.objectives.reconstruction import ReconstructionLoss
from dlam.objectives.reversal import ReversalLoss

__all__ = [
    "CompositionLoss",
    "DLAMLoss",
    "PriorLoss",
    "ReconstructionLoss",
    "ReversalLoss",
    "check_finite_losses",
    "gaussian_kl",
    "posterior_discrepancy",
    "FlowMatchingLoss",
    "euler_integrate",
    "flow_interpolate",
    "flow_target_velocity",
    "masked_flow_error",
    "sample_flow_time",
]
