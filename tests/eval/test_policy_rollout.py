"""MetaWorld evaluation episodes: what an episode draws (env and flow noise) comes from its
identity, not from the process that runs it or from what ran before."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch
from policy_fakes import TASKS, save_tiny_policy

from dlam.eval.metaworld_benchmark import MetaWorldBenchmark
from dlam.eval.policy_rollout import (
    EpisodeJob,
    EpisodeOutcome,
    episode_noise_seed,
    init_policy_worker,
    run_episode,
)
from dlam.eval.worker_pool import run_jobs
from dlam.training import load_policy

pytestmark = pytest.mark.mujoco

#: Steps of every test episode (re-planning every 2 steps of the horizon-4 chunks).
STEPS = 6
REPLAN = 2


def episode_jobs(checkpoint: Path) -> list[EpisodeJob]:
    """reach episodes 0 and 1, push episode 0, as the MetaWorld benchmark plans them."""
    benchmark = MetaWorldBenchmark(
        protocol="alam",
        suite=None,
        tasks=list(TASKS),
        episodes_per_task=2,
        max_episode_steps=STEPS,
        replan_every=REPLAN,
    )
    jobs = benchmark.plan(load_policy(checkpoint), num_videos=0).jobs
    assert [(j.task, j.episode) for j in jobs] == [
        ("reach", 0),
        ("reach", 1),
        ("push", 0),
        ("push", 1),
    ]
    return jobs[:3]


def worker_args(checkpoint: Path) -> tuple:
    return (str(checkpoint), REPLAN, 1, "fp32", False)


def executed(outcomes: dict[int, EpisodeOutcome]) -> dict[int, torch.Tensor]:
    """Job index -> executed actions ``[T, A]`` of episodes that all ran to the end."""
    for index, outcome in outcomes.items():
        assert isinstance(outcome, EpisodeOutcome), (index, outcome)
        assert outcome.error is None, (index, outcome.error)
    return {index: outcome.actions for index, outcome in sorted(outcomes.items())}


@pytest.fixture(scope="module")
def checkpoint(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return save_tiny_policy(tmp_path_factory.mktemp("policy"), replan_every=REPLAN)


@pytest.fixture(scope="module")
def in_order(checkpoint: Path) -> dict[int, torch.Tensor]:
    """The reference: every job in this process, in plan order, after seeding torch with 0."""
    threads = torch.get_num_threads()
    worker = init_policy_worker(*worker_args(checkpoint))  # sets one thread
    try:
        torch.manual_seed(0)
        return executed(
            {i: run_episode(worker, job) for i, job in enumerate(episode_jobs(checkpoint))}
        )
    finally:
        torch.set_num_threads(threads)


class TestEpisodeSeeding:
    def test_noise_seed_depends_on_task_episode_and_seed(self):
        seeds = {
            episode_noise_seed(seed, task, episode)
            for seed in (0, 1)
            for task in TASKS
            for episode in (0, 1)
        }
        assert len(seeds) == 8
        assert episode_noise_seed(3, "reach", 1) == episode_noise_seed(3, "reach", 1)

    def test_episodes_are_distinct(self, in_order):
        assert all(actions.shape == (STEPS, 4) for actions in in_order.values())
        firsts = torch.stack([actions[0] for actions in in_order.values()])
        # different noise per episode: equal actions in the tests below are not a constant policy
        assert torch.cdist(firsts, firsts).add(torch.eye(len(firsts))).min() > 1e-3

    def test_any_order_and_prior_draws_in_process(self, checkpoint, in_order):
        jobs = episode_jobs(checkpoint)
        worker = init_policy_worker(*worker_args(checkpoint))
        torch.manual_seed(123)  # whatever the process drew before does not matter
        torch.rand(7)
        rng_before = torch.get_rng_state()
        reverse = executed({i: run_episode(worker, jobs[i]) for i in reversed(range(len(jobs)))})
        assert torch.equal(torch.get_rng_state(), rng_before)  # the caller's RNG is left alone
        for index, actions in in_order.items():
            torch.testing.assert_close(reverse[index], actions, rtol=0, atol=0)

    def test_two_worker_processes_match_in_process(self, checkpoint, in_order):
        jobs = episode_jobs(checkpoint)
        pooled = executed(
            dict(
                run_jobs(
                    jobs,
                    init=init_policy_worker,
                    init_args=worker_args(checkpoint),
                    run=run_episode,
                    num_workers=2,
                )
            )
        )
        assert sorted(pooled) == sorted(in_order)
        for index, actions in in_order.items():
            torch.testing.assert_close(pooled[index], actions, rtol=0, atol=0)
