"""``docs/RESULTS.md`` from stored metrics files: several seeds of several variants per benchmark.

Everything this package prints is computed from the files of the results store (``docs/results``;
:mod:`~dlam.eval.results.store`): across seeds a cell is ``mean ± sample std`` (``n`` seeds;
:mod:`~dlam.eval.results.cells`), and the claim checks compare seed-paired differences
(:mod:`~dlam.eval.results.claims`). Claims about DLAM's learned variance or ρ read "not testable
here" when σ or ρ did not move from its initial value (:mod:`~dlam.eval.results.variance_rule`).
A pretraining benchmark's section is :func:`render_benchmark` (its tables in
:mod:`~dlam.eval.results.pretrain_tables`; a test split's beside its validation windows in
:mod:`~dlam.eval.results.split_comparison`), a policy experiment's :func:`policy_tables`.
"""

from dlam.eval.results.cells import RECONSTRUCTION_BAND, seed_cell, threads_cell
from dlam.eval.results.claims import (
    VERDICTS,
    Claim,
    acceptance,
    claim_checks,
    claims,
    informative_variants,
)
from dlam.eval.results.document import provenance_lines, render_benchmark
from dlam.eval.results.policy_tables import policy_tables
from dlam.eval.results.pretrain_tables import cost_table
from dlam.eval.results.split_comparison import CheckpointMismatch, check_same_checkpoints
from dlam.eval.results.store import (
    ABLATION_VARIANTS,
    VARIANT_FIELDS,
    Benchmark,
    Page,
    SeedRun,
    is_finite,
    load_benchmark,
    load_pages,
    load_policy_store,
    page_of,
    seed_mean,
)
from dlam.eval.results.variance_rule import NOT_MOVED_RULE, moved, rho_moved, variance_moved

__all__ = [
    "ABLATION_VARIANTS",
    "NOT_MOVED_RULE",
    "RECONSTRUCTION_BAND",
    "VARIANT_FIELDS",
    "VERDICTS",
    "Benchmark",
    "CheckpointMismatch",
    "Claim",
    "Page",
    "SeedRun",
    "acceptance",
    "check_same_checkpoints",
    "claim_checks",
    "claims",
    "cost_table",
    "informative_variants",
    "is_finite",
    "load_benchmark",
    "load_pages",
    "load_policy_store",
    "moved",
    "page_of",
    "policy_tables",
    "provenance_lines",
    "render_benchmark",
    "rho_moved",
    "seed_cell",
    "seed_mean",
    "threads_cell",
    "variance_moved",
]
