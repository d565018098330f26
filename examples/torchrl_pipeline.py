"""dlam's pieces in a plain TorchRL pipeline, end to end, at toy sizes.

1. A TorchRL :class:`~torchrl.collectors.Collector` steps two MetaWorld envs (a
   :class:`~torchrl.envs.SerialEnv`; episodes of different lengths) with the scripted expert.
2. The collected frames become equal-gap triplets (``pixels [N, 3, 3, H, W]``, ``episode``,
   ``frame_index``, ``gap``: :mod:`dlam.keys`) in a
   :class:`~torchrl.data.TensorDictReplayBuffer` (which adds its own ``index``).
3. :class:`~dlam.objectives.DLAMLoss` trains an encoder and a decoder written here as plain
   :class:`~tensordict.nn.TensorDictModule` s ("bring your own encoder") for a few Adam steps.
4. :class:`~dlam.envs.latent_target.LatentTargetTransform` labels sampled policy windows with
   the (frozen) encoder: ``("latent_target", view) [B, H, K, d]``.
5. A tiny chunked :class:`~dlam.modules.FlowMatchingActor` is trained a few steps with
   :class:`~dlam.objectives.FlowMatchingLoss`, then rolled out in the same two envs with
   :func:`~dlam.modules.chunk_executor`: each env executes its own queued chunk and re-plans
   at its own resets.

Run it (MuJoCo renders offscreen)::

    MUJOCO_GL=osmesa python examples/torchrl_pipeline.py

It prints a few lines; :func:`main` returns what it measured (``tests/test_examples.py`` runs it).
"""

from __future__ import annotations

import argparse
from types import SimpleNamespace
from typing import Any

import torch
from tensordict import NonTensorStack, TensorDict, TensorDictBase
from tensordict.nn import TensorDictModule
from torch import nn
from torchrl.collectors import Collector
from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer
from torchrl.envs import InitTracker, SerialEnv, TransformedEnv

from dlam.envs import MetaWorldExpertPolicy, make_metaworld_env
from dlam.envs.instructions import metaworld_instruction
from dlam.envs.latent_target import LatentTargetTransform
from dlam.keys import (
    ACTION_CHUNK_KEY,
    EPISODE_KEY,
    FORWARD_PAIRS,
    GAP_KEY,
    INDEX_KEY,
    INSTRUCTION_KEY,
    PAIR_FRAMES,
    PAIRS,
    PIXELS_KEY,
    STATE_KEY,
    frame_window_key,
    image_key,
    latent_target_key,
    loc_key,
    log_var_key,
    recon_key,
)
from dlam.modules import FlowActorConfig, FlowMatchingActor, chunk_executor, frames_to_float
from dlam.objectives import DLAMLoss, FlowMatchingLoss

VIEW = "corner2"


class PairEncoder(nn.Module):
    """A user's transition encoder: a small CNN on the stacked (source, target) frames.

    Shapes: source, target float ``[B, 3, H, W]`` in [0, 1] → ``loc``, ``log_var``
    ``[B, K, d]`` (``log_var`` clipped to [-10, 2]).
    """

    def __init__(self, num_latents: int, latent_dim: int, width: int = 16) -> None:
        super().__init__()
        self.num_latents, self.latent_dim = num_latents, latent_dim
        self.net = nn.Sequential(
            nn.Conv2d(6, width, 4, stride=4),
            nn.SiLU(),
            nn.Conv2d(width, width, 4, stride=4),
            nn.SiLU(),
            nn.AdaptiveAvgPool2d(1),
            nn.Flatten(),
            nn.Linear(width, 2 * num_latents * latent_dim),
        )

    def encode(self, source: torch.Tensor, target: torch.Tensor) -> tuple[torch.Tensor, ...]:
        out = self.net(torch.cat([source, target], dim=1))
        loc, log_var = out.view(-1, 2, self.num_latents, self.latent_dim).unbind(1)
        return loc, log_var.clamp(-10.0, 2.0)

    def forward(self, pixels: torch.Tensor) -> tuple[torch.Tensor, ...]:
        """Triplet ``pixels [B, 3, 3, H, W]`` → ``(loc_p, log_var_p)`` for every pair of
        :data:`dlam.keys.PAIRS` in order: the TensorDictModule below names them."""
        frames = frames_to_float(pixels)
        out: list[torch.Tensor] = []
        for pair in PAIRS:
            source, target = PAIR_FRAMES[pair]
            out.extend(self.encode(frames[:, source], frames[:, target]))
        return tuple(out)

    def encode_pairs(self, frames: torch.Tensor, pairs: list[tuple[int, int]]) -> SimpleNamespace:
        """What :class:`~dlam.envs.latent_target.LatentTargetTransform` calls: frames
        ``[B, T, 3, H, W]`` and ``P`` (source, target) slots → ``.loc [P, B, K, d]``."""
        locs = [self.encode(frames[:, s], frames[:, t])[0] for s, t in pairs]
        return SimpleNamespace(loc=torch.stack(locs))


class PairDecoder(nn.Module):
    """A user's decoder: the target frame from the source frame and the latent mean.

    Shapes: source float ``[B, 3, H, W]``, loc ``[B, K, d]`` → recon ``[B, 3, H, W]``.
    """

    def __init__(self, num_latents: int, latent_dim: int, width: int = 16) -> None:
        super().__init__()
        self.film = nn.Linear(num_latents * latent_dim, width)
        self.inp = nn.Conv2d(3, width, 3, padding=1)
        self.out = nn.Conv2d(width, 3, 3, padding=1)

    def decode(self, source: torch.Tensor, loc: torch.Tensor) -> torch.Tensor:
        hidden = torch.relu(self.inp(source) + self.film(loc.flatten(1))[:, :, None, None])
        return source + self.out(hidden)

    def forward(self, pixels: torch.Tensor, *locs: torch.Tensor) -> tuple[torch.Tensor, ...]:
        """Triplet ``pixels`` and ``loc_p`` of each forward pair → ``recon_p`` of each."""
        frames = frames_to_float(pixels)
        return tuple(
            self.decode(frames[:, PAIR_FRAMES[pair][0]], loc)
            for pair, loc in zip(FORWARD_PAIRS, locs, strict=True)
        )


def make_encoder(num_latents: int, latent_dim: int) -> TensorDictModule:
    """The encoder as :class:`~dlam.objectives.DLAMLoss` takes it: reads ``pixels``, writes
    ``("latent", p, "loc" | "log_var")`` ``[B, K, d]`` for every pair."""
    out_keys = [key for pair in PAIRS for key in (loc_key(pair), log_var_key(pair))]
    net = PairEncoder(num_latents, latent_dim)
    return TensorDictModule(net, in_keys=[PIXELS_KEY], out_keys=out_keys)


def make_decoder(num_latents: int, latent_dim: int) -> TensorDictModule:
    """Reads ``pixels`` and the forward pairs' means, writes ``("recon", p)`` ``[B, 3, H, W]``."""
    in_keys = [PIXELS_KEY, *map(loc_key, FORWARD_PAIRS)]
    net = PairDecoder(num_latents, latent_dim)
    return TensorDictModule(net, in_keys=in_keys, out_keys=list(map(recon_key, FORWARD_PAIRS)))


def make_env(task: str, resolution: int, lengths: tuple[int, ...]) -> TransformedEnv:
    """One MetaWorld env per episode length, batched; ``is_init`` marks every env's resets."""
    makers = [
        lambda length=length: make_metaworld_env(
            task, cameras=[VIEW], resolution=resolution, max_episode_steps=length
        )
        for length in lengths
    ]
    return TransformedEnv(SerialEnv(len(lengths), makers), InitTracker())


def triplets(data: TensorDictBase, gap: int) -> TensorDict:
    """Every equal-gap triplet inside one episode of collected ``data [E, T]``."""
    frames, episode = data[image_key(VIEW)], data[EPISODE_KEY]
    rows = []
    for env in range(data.shape[0]):
        start = 0
        for t in range(data.shape[1] - 2 * gap):
            if t and episode[env, t] != episode[env, t - 1]:
                start = t
            if episode[env, t] == episode[env, t + 2 * gap]:
                rows.append((env, t, t - start))
    env, t, index = (torch.tensor(column) for column in zip(*rows, strict=True))
    steps = torch.stack([t, t + gap, t + 2 * gap], dim=1)
    return TensorDict(
        {
            PIXELS_KEY: frames[env[:, None], steps],
            EPISODE_KEY: episode[env, t],
            INDEX_KEY: index,
            GAP_KEY: torch.full_like(t, gap),
        },
        batch_size=[len(rows)],
    )


def policy_windows(data: TensorDictBase, horizon: int, instruction: str) -> TensorDict:
    """Every window of ``horizon`` steps inside one episode of ``data [E, T]``: the current
    image, state and instruction, the action chunk ``[N, H, A]`` and the frame window
    ``[N, H + 1, 3, H_img, W_img]`` that the latent targets are computed from."""
    episode = data[EPISODE_KEY]
    env, t = [], []
    for e in range(data.shape[0]):
        for s in range(data.shape[1] - horizon):
            if episode[e, s] == episode[e, s + horizon]:
                env.append(e)
                t.append(s)
    env, t = torch.tensor(env)[:, None], torch.tensor(t)[:, None]
    steps = t + torch.arange(horizon + 1)
    batch = TensorDict(
        {
            image_key(VIEW): data[image_key(VIEW)][env[:, 0], t[:, 0]],
            STATE_KEY: data[STATE_KEY][env[:, 0], t[:, 0]],
            ACTION_CHUNK_KEY: data["action"][env, steps[:, :-1]],
            frame_window_key(VIEW): data[image_key(VIEW)][env, steps],
        },
        batch_size=[len(env)],
    )
    batch.set(INSTRUCTION_KEY, NonTensorStack(*[instruction] * len(env), batch_size=[len(env)]))
    return batch


def main(
    *,
    task: str = "reach",
    resolution: int = 32,
    lengths: tuple[int, ...] = (10, 14),
    frames_per_env: int = 24,
    gap: int = 2,
    num_latents: int = 2,
    latent_dim: int = 8,
    dlam_steps: int = 10,
    flow_steps: int = 5,
    batch_size: int = 16,
    horizon: int = 4,
    replan_every: int = 3,
    rollout_steps: int = 16,
    seed: int = 0,
) -> dict[str, Any]:
    """Runs the pipeline.

    Keyword Args:
        task: the MetaWorld MT50 task.
        resolution: frame side in pixels (a multiple of 16).
        lengths: the episode length of each env of the batch (different lengths: the envs
            reset at different steps).
        frames_per_env: frames the collector gathers from each env.
        gap: the triplet frame gap k.
        num_latents, latent_dim: K and d of the latent.
        dlam_steps, flow_steps: Adam steps of the DLAM loss and of the flow-matching loss.
        batch_size: triplets / windows per step.
        horizon, replan_every: the actor's chunk length H and re-planning interval.
        rollout_steps: steps of the final rollout.
        seed: torch's seed.

    Returns:
        ``dlam_losses`` (the DLAM objective at each step), ``dlam_fixed`` (the objective on
        one fixed batch before and after training), ``flow_losses``, ``triplets`` (how many),
        ``latent_target`` (shape of the labelled targets), ``rollout`` (the ``[E, T]``
        tensordict of the chunked rollout) and ``replan_every``.
    """
    torch.manual_seed(seed)
    instruction = metaworld_instruction(task)
    env = make_env(task, resolution, lengths)

    # 1. collect with the scripted expert
    frames = frames_per_env * len(lengths)
    collector = Collector(
        env, MetaWorldExpertPolicy(task), frames_per_batch=frames, total_frames=frames
    )
    data = next(iter(collector))
    print(f"collected {tuple(data.batch_size)} steps")

    # 2. triplets into a replay buffer
    stored = triplets(data, gap)
    buffer = TensorDictReplayBuffer(
        storage=LazyTensorStorage(stored.shape[0]), batch_size=batch_size
    )
    buffer.extend(stored)
    print(f"{len(buffer)} triplets of gap {gap}, pixels {tuple(stored[PIXELS_KEY].shape[1:])}")

    # 3. DLAM pretraining with the user's encoder and decoder
    encoder = make_encoder(num_latents, latent_dim)
    loss = DLAMLoss(encoder, make_decoder(num_latents, latent_dim), variant="dlam")
    optimizer = torch.optim.Adam(loss.parameters(), lr=3e-3)
    fixed = buffer.sample()

    def objective(batch: TensorDictBase) -> torch.Tensor:
        return DLAMLoss.total(loss(batch))  # the sum of the (pre-weighted) loss_* entries

    with torch.no_grad():
        before = objective(fixed.clone()).item()
    dlam_losses = []
    for _ in range(dlam_steps):
        total = objective(buffer.sample())
        optimizer.zero_grad()
        total.backward()
        optimizer.step()
        dlam_losses.append(total.item())
    with torch.no_grad():
        after = objective(fixed.clone()).item()
    print(f"DLAM loss on a fixed batch: {before:.4f} -> {after:.4f} in {dlam_steps} steps")

    # 4. latent targets from the frozen encoder
    windows = policy_windows(data, horizon, instruction)
    label = LatentTargetTransform(encoder.module, [VIEW], horizon)
    batch = label(windows[torch.randperm(windows.shape[0])[:batch_size]])
    print(f"latent targets {tuple(batch[latent_target_key(VIEW)].shape)}")

    # 5. a chunked flow-matching actor, trained briefly, rolled out in the two envs
    config = FlowActorConfig(
        action_dim=4,
        horizon=horizon,
        views=(VIEW,),
        image_size=resolution,
        instructions=(instruction,),
        latent_views=(VIEW,),
        num_latents=num_latents,
        latent_dim=latent_dim,
        state_dim=4,
        width=32,
        depth=1,
        num_heads=2,
        num_steps=4,
    )
    actor = FlowMatchingActor(config)
    flow_loss = FlowMatchingLoss(actor)
    optimizer = torch.optim.Adam(actor.parameters(), lr=1e-3)
    flow_losses = []
    for _ in range(flow_steps):
        sample = label(windows[torch.randint(windows.shape[0], (batch_size,))])
        total = DLAMLoss.total(flow_loss(sample))  # any dlam loss: the sum of its loss_* entries
        optimizer.zero_grad()
        total.backward()
        optimizer.step()
        flow_losses.append(total.item())
    print(f"flow-matching loss {flow_losses[0]:.4f} -> {flow_losses[-1]:.4f}")

    policy = chunk_executor(actor, horizon=horizon, replan_every=replan_every)
    rollout = env.rollout(rollout_steps, policy, break_when_any_done=False)
    collector.shutdown()
    replans = rollout["is_init"].squeeze(-1).sum(-1).tolist()
    print(f"rollout {tuple(rollout['action'].shape)}, resets per env {replans}")
    return {
        "dlam_losses": dlam_losses,
        "dlam_fixed": (before, after),
        "flow_losses": flow_losses,
        "triplets": len(buffer),
        "latent_target": tuple(batch[latent_target_key(VIEW)].shape),
        "rollout": rollout,
        "replan_every": replan_every,
    }


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--task", default="reach")
    parser.add_argument("--dlam-steps", type=int, default=10)
    parser.add_argument("--flow-steps", type=int, default=5)
    args = parser.parse_args()
    main(task=args.task, dlam_steps=args.dlam_steps, flow_steps=args.flow_steps)
