"""The six pretraining variants of DESIGN §5, one config name each.

| name                | head           | composition          | reversal | prior |
| ------------------- | -------------- | -------------------- | -------- | ----- |
| ``lam``             | deterministic  | none                 | no       | no    |
| ``alam``            | deterministic  | additive             | yes      | no    |
| ``dlam_no_relations`` | gaussian     | none                 | no       | KL    |
| ``dlam_mean_only``  | fixed σ = 1    | normalized, ρ = 0    | yes      | KL    |
| ``dlam_rho0``       | gaussian       | normalized, ρ = 0    | yes      | KL    |
| ``dlam``            | gaussian       | normalized, learned ρ | yes     | KL    |
"""

from __future__ import annotations

from dataclasses import dataclass

from dlam.registry import Registry

__all__ = ["VARIANTS", "VariantSpec", "get_variant"]


@dataclass(frozen=True)
class VariantSpec:
    """What one variant switches on.

    Attributes:
        name: the config name.
        head: Gaussian-head mode (``"gaussian"``, ``"fixed_sigma"``, ``"deterministic"``).
        composition: ``"normalized"``, ``"additive"`` or ``None`` (no composition loss).
        reversal: whether the reversal loss is on.
        prior: whether the KL prior is on.
        learn_rho: whether ρ is learned (otherwise ρ = 0).
        operator: the pairwise operator used for cumulative composition at evaluation.
    """

    name: str
    head: str
    composition: str | None
    reversal: bool
    prior: bool
    learn_rho: bool
    operator: str

    @property
    def distributional(self) -> bool:
        return self.head != "deterministic"


#: Variant name -> :class:`VariantSpec`, in the order of the table above.
VARIANTS: Registry[VariantSpec] = Registry(
    "variant",
    {
        spec.name: spec
        for spec in (
            VariantSpec("lam", "deterministic", None, False, False, False, "additive"),
            VariantSpec("alam", "deterministic", "additive", True, False, False, "additive"),
            VariantSpec("dlam_no_relations", "gaussian", None, False, True, False, "normalized"),
            VariantSpec(
                "dlam_mean_only", "fixed_sigma", "normalized", True, True, False, "normalized"
            ),
            VariantSpec("dlam_rho0", "gaussian", "normalized", True, True, False, "normalized"),
            VariantSpec("dlam", "gaussian", "normalized", True, True, True, "normalized"),
        )
    },
)


def get_variant(name: str | VariantSpec) -> VariantSpec:
    """Look a variant up by name; an unknown name raises a ``ValueError`` listing the valid ones."""
    return name if isinstance(name, VariantSpec) else VARIANTS[name]
