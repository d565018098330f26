"""A test split beside its validation windows: the same checkpoints (checked by the digests of
their weights), each variant's measures on both, and the claims' verdicts on both."""

from __future__ import annotations

from collections.abc import Callable

from dlam.eval.results.cells import RECONSTRUCTION_BAND, band_value, info_value, seed_cell
from dlam.eval.results.claims import claim_checks
from dlam.eval.results.store import Benchmark, Metrics
from dlam.eval.tables import markdown_table

__all__ = ["CheckpointMismatch", "check_same_checkpoints", "split_claims_table", "split_table"]

#: The run fact that names a checkpoint's weights (the sha256 of its ``model.safetensors``).
MODEL_DIGEST = "model_sha256"

#: One measure set side by side: ``(column, getter, digits, signed)``.
Measure = tuple[str, Callable[[Metrics], float], int, bool]

#: The measures set side by side.
SPLIT_MEASURES: tuple[Measure, ...] = (
    ("true z − z=0 (dB)", info_value("gap_zero_db_mean"), 2, True),
    ("true z − other z (dB)", info_value("gap_shuffled_db_mean"), 2, True),
    ("R_comp 3k–5k", band_value("3k-5k", "r_comp"), 3, False),
    ("R_rev 1k–2k", band_value("1k-2k", "r_rev"), 3, False),
    ("direct PSNR 3k–5k", band_value(RECONSTRUCTION_BAND, "direct_psnr"), 2, False),
    ("cumul. PSNR 3k–5k", band_value(RECONSTRUCTION_BAND, "cumulative_psnr"), 2, False),
    ("copy-source PSNR 3k–5k", band_value(RECONSTRUCTION_BAND, "copy_source_psnr"), 2, False),
)


class CheckpointMismatch(ValueError):
    """A test split's runs are not the checkpoints its validation section measured."""


def check_same_checkpoints(test: Benchmark, validation: Benchmark) -> None:
    """Refuse to set ``test`` beside ``validation`` unless every run of every test seed is a
    checkpoint of the validation section's same seed and variant, with the same weights.

    Raises:
        CheckpointMismatch: a test seed or variant the validation section lacks, a run without
            a recorded weights digest on either side, or two digests that differ.
    """
    by_seed = {s.seed: s for s in validation.seeds}
    for seed in test.seeds:
        other = by_seed.get(seed.seed)
        if other is None:
            raise CheckpointMismatch(
                f"{test.name}: seed {seed.seed} is not a seed of {validation.name} "
                f"(it has {sorted(by_seed)})"
            )
        for variant in test.variants:
            ours = seed.runs.get(variant, {}).get(MODEL_DIGEST)
            theirs = other.runs.get(variant, {}).get(MODEL_DIGEST)
            if ours is None or theirs is None:
                raise CheckpointMismatch(
                    f"{test.name}: seed {seed.seed}/{variant} has no recorded weights digest in "
                    f"{test.name if ours is None else validation.name}; gather both experiments "
                    "again in the session that holds their checkpoints"
                )
            if ours != theirs:
                raise CheckpointMismatch(
                    f"{test.name}: seed {seed.seed}/{variant} evaluated weights {ours[:12]}…, "
                    f"{validation.name} measured {theirs[:12]}…: not the same checkpoint"
                )


def _pair(test: Benchmark, validation: Benchmark, variant: str, measure: Measure) -> str:
    _, get, digits, signed = measure
    cells = [
        seed_cell(bench.values(variant, get), digits, signed=signed) for bench in (validation, test)
    ]
    return " / ".join(cells)


def split_table(test: Benchmark, validation: Benchmark) -> str:
    """Per variant, each of :data:`SPLIT_MEASURES` as ``validation / test`` (across seeds)."""
    header = ["variant"] + [f"{m[0]}: validation / test" for m in SPLIT_MEASURES]
    rows = [
        [v] + [_pair(test, validation, v, m) for m in SPLIT_MEASURES]
        for v in test.variants
        if v in validation.variants
    ]
    return markdown_table(header, rows)


def split_claims_table(test: Benchmark, validation: Benchmark) -> str:
    """The paper's claims checked on both: ``claim | validation | test`` (the test's claims, in
    its order; a claim the validation section does not check reads ``n/a``)."""
    checked = dict(claim_checks(validation))
    rows = [[claim, checked.get(claim, "n/a"), verdict] for claim, verdict in claim_checks(test)]
    return markdown_table(["claim", "validation", "test"], rows)
