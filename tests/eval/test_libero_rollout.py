"""LIBERO evaluation trials (on the policy tests' fake LIBERO env, whose observations are
constant): the flow's noise follows the trial's identity, not the order of the trials or the
caller's RNG."""

from __future__ import annotations

import torch
from policy.libero_fakes import FAKE_SUITES, make_fake_env
from policy.policy_helpers import LIBERO_ACTION_DIM, LIBERO_STATE_DIM, LIBERO_VIEWS
from policy_fakes import save_tiny_policy

from dlam.eval.libero_rollout import LiberoEpisodeJob, LiberoPolicyWorker, run_libero_episode
from dlam.eval.policy_rollout import PolicyWorker
from dlam.training import load_policy

STEPS = 5
SUITE = "libero_spatial"


def jobs() -> list[LiberoEpisodeJob]:
    """Trials 0 and 1 of task 0 and trial 0 of task 1, seeded as the LIBERO benchmark does
    (``preset seed + trial``: the same seed for trial 0 of both tasks), from odd init states
    (the fake env never succeeds from those: every trial runs ``STEPS`` steps)."""
    return [
        LiberoEpisodeJob(
            suite=SUITE,
            task_id=task,
            trial=trial,
            init_state_id=2 * trial + 1,
            env_preset="default",
            max_steps=STEPS,
            seed=7 + trial,
        )
        for task, trial in ((0, 0), (0, 1), (1, 0))
    ]


def run_all(worker: LiberoPolicyWorker, order: list[int]) -> dict[int, torch.Tensor]:
    trials = jobs()
    outcomes = {i: run_libero_episode(worker, trials[i]) for i in order}
    assert all(o.error is None for o in outcomes.values()), outcomes
    return {i: outcomes[i].actions for i in sorted(outcomes)}


def test_trial_noise_follows_the_trial_not_the_order(tmp_path):
    checkpoint = save_tiny_policy(
        tmp_path,
        action_dim=LIBERO_ACTION_DIM,
        state_dim=LIBERO_STATE_DIM,
        views=LIBERO_VIEWS[:1],
        instructions=tuple(FAKE_SUITES[SUITE][:2]),
    )
    loaded = load_policy(checkpoint)
    worker = LiberoPolicyWorker(
        PolicyWorker(loaded.actor, loaded.config, 2, precision="fp32"),
        make_env=make_fake_env,
    )
    torch.manual_seed(0)
    forward = run_all(worker, [0, 1, 2])
    torch.manual_seed(5)
    rng_before = torch.get_rng_state()
    backward = run_all(worker, [2, 1, 0])
    assert torch.equal(torch.get_rng_state(), rng_before)  # the caller's RNG is left alone
    for index, actions in forward.items():
        assert actions.shape == (STEPS, LIBERO_ACTION_DIM)
        torch.testing.assert_close(backward[index], actions, rtol=0, atol=0)
    # two trials of one task (same observations) and trial 0 of two tasks (same env seed)
    # draw different noise
    assert (forward[0] - forward[1]).abs().max() > 1e-3
    assert (forward[0] - forward[2]).abs().max() > 1e-3
