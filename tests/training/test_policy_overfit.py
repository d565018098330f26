"""A tiny flow-matching actor fits a handful of demonstration chunks: the loss falls and the
generated chunks reproduce the demonstrations (the untrained actor's do not)."""

from __future__ import annotations

import torch
from policy_batches import actor_config, demonstrations
from tensordict import TensorDict

from dlam.keys import ACTION_CHUNK_KEY
from dlam.modules import FlowMatchingActor
from dlam.objectives import FlowMatchingLoss

#: Adam steps.
STEPS = 400
#: Copies of the demonstrations per batch: more (noise, τ) draws per step, a less noisy gradient.
REPEATS = 16
#: Accepted mean and largest |generated − demonstrated| action after training (the actions are
#: in [-0.8, 0.8]; measured here: 0.013 and 0.125; untrained: about 0.7 and 1.7).
MEAN_TOLERANCE, MAX_TOLERANCE = 0.04, 0.3
#: Factor by which the flow-matching MSE (mean of the last 20 steps vs the first 20) must fall
#: (measured: about 100).
LOSS_FACTOR = 20.0


def generated(actor: FlowMatchingActor, batch: TensorDict) -> torch.Tensor:
    """The action chunks ``[N, H, A]`` the actor generates from fixed noise."""
    actor.eval()
    with torch.no_grad():
        action, _ = actor.generate(batch, generator=torch.Generator().manual_seed(1))
    return action


def test_tiny_actor_overfits_a_few_demonstrations():
    threads = torch.get_num_threads()
    torch.set_num_threads(1)  # the shared cores are contended: one thread is the fast choice
    try:
        fit_and_check()
    finally:
        torch.set_num_threads(threads)


def fit_and_check() -> None:
    """The test's body (on one thread)."""
    torch.manual_seed(0)
    actor = FlowMatchingActor(actor_config())
    loss = FlowMatchingLoss(actor, error="mse")
    batch = demonstrations()
    demo = batch[ACTION_CHUNK_KEY]
    untrained = (generated(actor, batch) - demo).abs()
    # the tolerances are far from what an untrained actor (or the zero chunk) achieves
    assert untrained.mean() > 4 * MEAN_TOLERANCE and untrained.max() > 2 * MAX_TOLERANCE
    assert demo.abs().mean() > 4 * MEAN_TOLERANCE

    optimizer = torch.optim.Adam(actor.parameters(), lr=1e-2)
    schedule = torch.optim.lr_scheduler.CosineAnnealingLR(optimizer, STEPS)
    repeated = torch.cat([batch] * REPEATS)
    actor.train()
    curve = []
    for _ in range(STEPS):
        out = loss(repeated)
        optimizer.zero_grad()
        out["loss_action"].backward()
        optimizer.step()
        schedule.step()
        curve.append(float(out["fm_action"]))
    first, last = sum(curve[:20]) / 20, sum(curve[-20:]) / 20
    assert last * LOSS_FACTOR < first, (first, last)

    error = (generated(actor, batch) - demo).abs()
    assert error.mean() < MEAN_TOLERANCE, error.mean(dim=(1, 2))
    assert error.max() < MAX_TOLERANCE, error.amax(dim=(1, 2))
