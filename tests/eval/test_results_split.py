"""A test split beside its validation windows: the checkpoint check, the side-by-side cells, the
section's cost, and the weights digest the gather records."""

from __future__ import annotations

import hashlib

import pytest
import torch
from results_fakes import fake_metrics, write_experiment_seed

from dlam.eval.results import Benchmark, SeedRun, load_benchmark, render_benchmark
from dlam.eval.results.split_comparison import (
    CheckpointMismatch,
    check_same_checkpoints,
    split_claims_table,
    split_table,
)
from dlam.experiments import Experiment
from dlam.recipes.results import gather_benchmark, render_pages
from dlam.training.checkpoint import CheckpointManager, weights_file_sha256


def _bench(name: str, *, gap: float, r_rev: float, digests: dict[str, str | None]) -> Benchmark:
    """One seed of alam and dlam with the given gap and R_rev (every span), each run's weights
    digest ``digests[variant]`` (``None``: not recorded)."""
    metrics = {
        v: fake_metrics(
            r_comp=[0.0, 0.4, 0.4, 0.4],
            r_rev=[r_rev] * 4,
            psnr=[20.0] * 4,
            gap=gap,
            collapsed=False,
        )
        for v in ("alam", "dlam")
    }
    runs = {
        v: {"wall_s": 600.0, "steps": 10, "batch_size": 2}
        | ({} if d is None else {"model_sha256": d})
        for v, d in digests.items()
    }
    seed = SeedRun(0, metrics, runs, {"hardware": "test"})
    return Benchmark(name, {"hardware": "test"}, [seed], extra_wall_s={"evaluation": 120.0})


SAME = {"alam": "a" * 64, "dlam": "d" * 64}


def test_the_same_weights_pass_and_other_or_unrecorded_weights_are_refused() -> None:
    validation = _bench("val", gap=4.0, r_rev=1.0, digests=SAME)
    check_same_checkpoints(_bench("test", gap=2.5, r_rev=0.5, digests=SAME), validation)
    other = _bench("test", gap=2.5, r_rev=0.5, digests={**SAME, "dlam": "e" * 64})
    with pytest.raises(CheckpointMismatch, match=r"seed 0/dlam evaluated weights eeee.*dddd"):
        check_same_checkpoints(other, validation)
    unrecorded = _bench("test", gap=2.5, r_rev=0.5, digests={**SAME, "alam": None})
    with pytest.raises(CheckpointMismatch, match=r"seed 0/alam has no recorded .* in test"):
        check_same_checkpoints(unrecorded, validation)
    later_seed = _bench("test", gap=2.5, r_rev=0.5, digests=SAME)
    later_seed.seeds[0].seed = 3
    with pytest.raises(CheckpointMismatch, match=r"seed 3 is not a seed of val \(it has \[0\]\)"):
        check_same_checkpoints(later_seed, validation)


def test_each_cell_reads_validation_then_test() -> None:
    validation = _bench("val", gap=4.0, r_rev=1.0, digests=SAME)
    test = _bench("test", gap=2.5, r_rev=0.5, digests=SAME)
    rows = {
        line.split(" | ")[0].lstrip("| "): line
        for line in split_table(test, validation).split("\n")
    }
    # gap over z = 0, over another window's z (half the gap in the fakes), R_comp 3k–5k (0.4),
    # R_rev 1k–2k, direct PSNR (psnr + 1), cumulative PSNR, copy-source PSNR (20)
    assert rows["dlam"] == (
        "| dlam | +4.00 / +2.50 | +2.00 / +1.25 | 0.400 / 0.400 | 1.000 / 0.500 | 21.00 / 21.00 "
        "| 20.00 / 20.00 | 20.00 / 20.00 |"
    )
    claims = split_claims_table(test, validation)
    # the same claim, its verdict on each split: DLAM's R_rev equals ALAM's on both (not below)
    assert "| DLAM's R_rev is below ALAM's at every span | fails: at 0/4 spans" in claims


def test_a_test_split_section_sets_the_two_side_by_side_and_counts_its_own_steps() -> None:
    validation = _bench("val", gap=4.0, r_rev=1.0, digests=SAME)
    test = _bench("test", gap=2.5, r_rev=0.5, digests=SAME)
    page = render_benchmark(test, title="T", description="D", validation=validation)
    # 2 min of evaluation; the two 10-minute trainings belong to the validation section
    assert "- wall time: 2.0 min in all (evaluation 2.0 min); the checkpoints' training is " in page
    assert "### Beside the validation windows (`val`: the same checkpoints)" in page
    assert "### Cost" not in page
    alone = render_benchmark(test, title="T", description="D")
    assert "- wall time: 22.0 min in all (of which evaluation 2.0 min)" in alone
    assert "### Cost" in alone
    other = _bench("test", gap=2.5, r_rev=0.5, digests={**SAME, "dlam": "e" * 64})
    with pytest.raises(CheckpointMismatch):
        render_benchmark(other, title="T", description="D", validation=validation)


def test_gather_records_the_sha256_of_the_latest_weights_file(tmp_path) -> None:
    source = tmp_path / "runs" / "exp"
    write_experiment_seed(source, 0)
    manager = CheckpointManager(source / "seed0" / "lam" / "checkpoints")
    for step in (1, 2):
        model = torch.nn.Linear(2, 2)
        torch.nn.init.constant_(model.weight, float(step))
        final = manager.save(step, model=model, trainer_state={}, config={}, variant="lam")
    store = tmp_path / "store" / "exp"
    assert gather_benchmark(source, store) == 1
    recorded = load_benchmark(store).seeds[0].runs["lam"]["model_sha256"]
    assert recorded == hashlib.sha256((final / "model.safetensors").read_bytes()).hexdigest()
    assert recorded == weights_file_sha256(source / "seed0" / "lam")


def test_a_run_without_a_checkpoint_records_no_weights_digest(tmp_path) -> None:
    source = tmp_path / "runs" / "exp"
    write_experiment_seed(source, 0)
    assert gather_benchmark(source, tmp_path / "store" / "exp") == 1
    assert "model_sha256" not in load_benchmark(tmp_path / "store" / "exp").seeds[0].runs["lam"]


def test_a_test_split_whose_validation_section_has_no_results_is_refused(tmp_path) -> None:
    store = tmp_path / "docs" / "results"
    write_experiment_seed(tmp_path / "runs" / "test_split", 0)
    assert gather_benchmark(tmp_path / "runs" / "test_split", store / "test_split") == 1
    experiments = (
        Experiment("val", "pretrain", "Validation", "The validation windows."),
        Experiment("test_split", "pretrain", "Test", "The test split.", validation="val"),
    )
    with pytest.raises(FileNotFoundError, match=r"test_split .* of val, whose results are not"):
        render_pages(store, tmp_path / "docs" / "RESULTS.md", experiments=experiments)
