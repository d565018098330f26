"""run_jobs: results, raised errors, crashed and hung workers each cost exactly their own job."""

from __future__ import annotations

import pytest
from pool_jobs import init_fail, init_offset, run_job

from dlam.eval.worker_pool import JobFailure, run_jobs


def test_results_errors_crashes_and_hangs_are_per_job() -> None:
    jobs = [("ok", 1), ("raise", 2), ("ok", 3), ("crash", 4), ("ok", 5), ("hang", 6), ("ok", 7)]
    out = dict(
        run_jobs(jobs, init=init_offset, init_args=(100,), run=run_job, num_workers=2, timeout_s=5)
    )
    assert sorted(out) == list(range(len(jobs)))  # every job exactly once
    for i in (0, 2, 4, 6):
        assert out[i][0] == jobs[i][1] + 100  # init ran in the worker
    assert out[1] == JobFailure("ValueError: bad job 2")
    assert out[3] == JobFailure("worker crashed (exit code 3)")
    assert out[5] == JobFailure("worker hung: killed after 5 s")
    # two workers to start with, a replacement after the crash and one after the hang
    assert 2 <= len({out[i][1] for i in (0, 2, 4, 6)}) <= 4


def test_one_worker_runs_in_order() -> None:
    jobs = [("ok", i) for i in range(4)]
    out = list(run_jobs(jobs, init=init_offset, init_args=(0,), run=run_job, num_workers=1))
    assert [i for i, _ in out] == [0, 1, 2, 3]
    assert len({pid for _, (_, pid) in out}) == 1


def test_rejects_no_workers() -> None:
    with pytest.raises(ValueError, match="num_workers"):
        list(run_jobs([1], init=init_offset, run=run_job, num_workers=0))


def test_a_worker_that_cannot_start_stops_the_run() -> None:
    with pytest.raises(RuntimeError, match="failed to start"):
        list(run_jobs([("ok", 1)], init=init_fail, run=run_job, num_workers=1))
