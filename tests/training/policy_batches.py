"""Fixed policy batches and a tiny actor config for the policy-training tests."""

from __future__ import annotations

from typing import Any

import torch
from policy.policy_helpers import actor_config as policy_actor_config
from tensordict import NonTensorStack, TensorDict

from dlam.keys import ACTION_CHUNK_KEY, INSTRUCTION_KEY, STATE_KEY, image_key
from dlam.modules import FlowActorConfig

VIEW = "corner2"
INSTRUCTIONS = ("reach the goal", "push the puck")
#: Demonstrations, horizon, action size.
N, H, A = 4, 4, 4


def demonstrations(n: int = N, seed: int = 0) -> TensorDict:
    """``n`` fixed (16 px image, 4-dim state, instruction, action chunk ``[H, A]`` in
    [-0.8, 0.8]) samples; distinct images, states and chunks, two instructions."""
    g = torch.Generator().manual_seed(seed)
    batch = TensorDict(
        {
            image_key(VIEW): torch.randint(0, 256, (n, 3, 16, 16), generator=g, dtype=torch.uint8),
            STATE_KEY: torch.randn(n, 4, generator=g),
            ACTION_CHUNK_KEY: (torch.rand(n, H, A, generator=g) * 2 - 1) * 0.8,
        },
        batch_size=[n],
    )
    texts = [INSTRUCTIONS[i % 2] for i in range(n)]
    batch.set(INSTRUCTION_KEY, NonTensorStack(*texts, batch_size=[n]))
    return batch


def actor_config(**overrides: Any) -> FlowActorConfig:
    """The policy tests' actor, action-only on :func:`demonstrations`' view and instructions,
    horizon 4, 10 Euler steps."""
    base: dict[str, Any] = dict(
        views=(VIEW,),
        instructions=INSTRUCTIONS,
        latent_views=(),
        num_latents=0,
        latent_dim=0,
        horizon=H,
        num_steps=10,
    )
    return policy_actor_config(**{**base, **overrides})
