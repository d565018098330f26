"""ChunkExecutor: one action of the queued chunk per step, re-planning every ``replan_every``
steps and at every reset, so no action of an episode comes from the previous episode's chunk."""

from __future__ import annotations

import pytest
import torch
from tensordict import TensorDict, TensorDictBase
from tensordict.nn import TensorDictModuleBase
from torchrl.collectors import Collector
from torchrl.data import Bounded, Composite, Unbounded
from torchrl.envs import EnvBase, InitTracker, SerialEnv, TransformedEnv

from dlam.keys import ACTION_CHUNK_KEY
from dlam.modules import ChunkExecutor, chunk_executor

HORIZON, ACTION_DIM = 4, 3


class TaggingActor(TensorDictModuleBase):
    """Writes chunks ``[*B, H, 3]`` whose step ``h`` is ``(observation, call index, h)`` (the
    observation tells the env and episode the chunk was made in); records the batch size of
    every call in ``batches``."""

    def __init__(self) -> None:
        super().__init__()
        self.in_keys, self.out_keys = ["observation"], [ACTION_CHUNK_KEY]
        self.calls = 0
        self.batches: list[tuple[int, ...]] = []

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        batch = tensordict.batch_size
        steps = torch.arange(HORIZON, dtype=torch.float32).expand(*batch, HORIZON)
        observed = tensordict["observation"][..., :1].expand(*batch, HORIZON)
        call = torch.full((*batch, HORIZON), float(self.calls))
        tensordict.set(ACTION_CHUNK_KEY, torch.stack([observed, call, steps], dim=-1))
        self.calls += 1
        self.batches.append(tuple(batch))
        return tensordict


class EpisodeCounterEnv(EnvBase):
    """Observes ``offset`` + the index of its current episode (counted from 0 at the first
    reset); an episode is done after ``length`` steps."""

    def __init__(self, length: int, offset: int = 0) -> None:
        super().__init__(batch_size=torch.Size([]))
        self.length, self.offset = length, offset
        self.episode, self.t = -1, 0
        self.observation_spec = Composite(observation=Unbounded(shape=(1,)))
        self.action_spec = Bounded(-1e6, 1e6, shape=(ACTION_DIM,))
        self.reward_spec = Unbounded(shape=(1,))

    def _reset(self, tensordict: TensorDictBase | None) -> TensorDict:
        self.episode, self.t = self.episode + 1, 0
        return TensorDict({"observation": torch.tensor([float(self.offset + self.episode)])})

    def _step(self, tensordict: TensorDictBase) -> TensorDict:
        self.t += 1
        done = torch.tensor([self.t >= self.length])
        return TensorDict(
            {
                "observation": torch.tensor([float(self.offset + self.episode)]),
                "reward": torch.zeros(1),
                "done": done,
                "terminated": done.clone(),
            }
        )

    def _set_seed(self, seed: int | None) -> None:
        pass


def make_env(length: int) -> TransformedEnv:
    return TransformedEnv(EpisodeCounterEnv(length), InitTracker())


def tags(rollout: TensorDictBase) -> list[tuple[int, int, int]]:
    """``(episode the chunk was made in, actor call, chunk step)`` of every executed action."""
    return [tuple(int(v) for v in action) for action in rollout["action"]]


#: Two envs whose episodes end at different steps (5 and 2 steps; env 1 observes 100 + its
#: episode), executed with ``replan_every`` 3.
LENGTHS, OFFSETS, REPLAN, STEPS = (5, 2), (0, 100), 3, 10


def make_batched_env() -> TransformedEnv:
    makers = [
        lambda length=length, offset=offset: EpisodeCounterEnv(length, offset)
        for length, offset in zip(LENGTHS, OFFSETS, strict=True)
    ]
    return TransformedEnv(SerialEnv(2, makers), InitTracker())


def expected_batched_tags() -> tuple[list[list[tuple[int, int]]], list[tuple[int, ...]]]:
    """Per env, ``(observation, chunk step)`` of each of ``STEPS`` executed actions, and the
    batch size of every actor call, for envs that each re-plan at their own resets and after
    ``REPLAN`` of their own steps: at step ``t`` env ``i`` is ``t % L_i`` steps into episode
    ``t // L_i``, and ``(t % L_i) % REPLAN`` steps into its chunk."""
    per_env = [
        [(offset + t // length, (t % length) % REPLAN) for t in range(STEPS)]
        for length, offset in zip(LENGTHS, OFFSETS, strict=True)
    ]
    replanning = [sum(steps[t][1] == 0 for steps in per_env) for t in range(STEPS)]
    return per_env, [(n,) for n in replanning if n]


def check_batched_actions(
    actions: torch.Tensor, actor: TaggingActor, *, probe_calls: int = 0
) -> None:
    """``actions [2, STEPS, 3]``: each env's actions come from chunks made from its own
    observation after its latest reset, at the chunk step it has reached; a chunk that an env
    keeps executing is the one it was given (one call index per chunk). The actor is called on
    the re-planning envs only, after ``probe_calls`` calls made before the rollout."""
    per_env, batches = expected_batched_tags()
    for env, expected in enumerate(per_env):
        got = [(int(a[0]), int(a[2])) for a in actions[env]]
        assert got == expected, f"env {env}"
        calls = [int(a[1]) for a in actions[env]]
        for t in range(1, STEPS):
            assert (calls[t] == calls[t - 1]) == (expected[t][1] > 0), f"env {env} step {t}"
    assert actor.batches[probe_calls:] == batches


class TestChunkExecutor:
    def test_replans_every_n_steps_within_an_episode(self):
        policy = chunk_executor(TaggingActor(), horizon=HORIZON, replan_every=3)
        rollout = make_env(7).rollout(10, policy, break_when_any_done=True)
        expected = [(0, 0, 0), (0, 0, 1), (0, 0, 2), (0, 1, 0), (0, 1, 1), (0, 1, 2), (0, 2, 0)]
        assert tags(rollout) == expected
        # the chunk written at steps between re-plans is the queued one, not a fresh one
        torch.testing.assert_close(rollout[ACTION_CHUNK_KEY][1], rollout[ACTION_CHUNK_KEY][0])

    @pytest.mark.parametrize("length", [1, 2, 3])
    def test_a_new_episode_starts_from_a_new_chunk(self, length):
        """Episodes of ``length`` steps end with part of a chunk still queued (replan_every
        3): the next episode's actions come from chunks generated in it."""
        actor = TaggingActor()
        policy = chunk_executor(actor, horizon=HORIZON, replan_every=3)
        env = make_env(length)
        first = tags(env.rollout(10, policy, break_when_any_done=True))
        second = tags(env.rollout(10, policy, break_when_any_done=True))
        assert len(first) == len(second) == length
        assert [t[0] for t in first] == [0] * length
        assert [t[0] for t in second] == [1] * length  # made from episode 1's observation
        assert second[0][1] == first[-1][1] + 1 and second[0][2] == 0

    def test_auto_reset_inside_one_rollout_replans(self):
        policy = chunk_executor(TaggingActor(), horizon=HORIZON, replan_every=3)
        rollout = make_env(2).rollout(5, policy, break_when_any_done=False)
        assert tags(rollout) == [(0, 0, 0), (0, 0, 1), (1, 1, 0), (1, 1, 1), (2, 2, 0)]

    def test_batched_envs_replan_at_their_own_resets(self):
        """SerialEnv of two envs resetting at different steps (env 1 every 2 steps, env 0 every
        5): only the env at a reset re-plans; the other keeps executing its queued chunk."""
        actor = TaggingActor()
        policy = chunk_executor(actor, horizon=HORIZON, replan_every=REPLAN)
        env = make_batched_env()
        rollout = env.rollout(STEPS, policy, break_when_any_done=False)
        env.close()
        assert rollout["action"].shape == (2, STEPS, ACTION_DIM)
        check_batched_actions(rollout["action"], actor)
        # the chunk recorded at a step is the one the env executes from
        chunks, actions = rollout[ACTION_CHUNK_KEY], rollout["action"]
        steps = actions[..., 2].long()
        torch.testing.assert_close(
            chunks.gather(-2, steps[..., None, None].expand(-1, -1, 1, ACTION_DIM)).squeeze(-2),
            actions,
        )

    def test_collector_with_two_envs(self):
        actor = TaggingActor()
        policy = chunk_executor(actor, horizon=HORIZON, replan_every=REPLAN)
        collector = Collector(
            make_batched_env(), policy, frames_per_batch=2 * STEPS, total_frames=2 * STEPS
        )
        batches = list(collector)
        collector.shutdown()
        assert len(batches) == 1 and batches[0]["action"].shape == (2, STEPS, ACTION_DIM)
        # the Collector runs the policy once at construction to learn its output keys
        check_batched_actions(batches[0]["action"], actor, probe_calls=1)

    def test_refuses_another_batch_mid_episode(self):
        policy = chunk_executor(TaggingActor(), horizon=HORIZON, replan_every=REPLAN)
        td = TensorDict(
            {"observation": torch.zeros(2, 1), "is_init": torch.ones(2, 1, dtype=bool)}, [2]
        )
        policy(td)
        td3 = TensorDict(
            {"observation": torch.zeros(3, 1), "is_init": torch.zeros(3, 1, dtype=bool)}, [3]
        )
        with pytest.raises(ValueError, match=r"queues chunks of batch \(2,\); got batch \(3,\)"):
            policy(td3)
        td3["is_init"][:] = True
        assert policy(td3)["action"].shape == (3, ACTION_DIM)

    def test_reset_forgets_the_queue(self):
        actor = TaggingActor()
        policy = chunk_executor(actor, horizon=HORIZON, replan_every=3)
        td = TensorDict({"observation": torch.zeros(1), "is_init": torch.tensor([True])})
        policy(td)
        td["is_init"] = torch.tensor([False])
        assert policy(td)["action"].tolist() == [0, 0, 1]
        policy.reset()
        assert policy(td)["action"].tolist() == [0, 1, 0]

    def test_refuses_a_step_without_the_reset_flag(self):
        """Without ``is_init`` (an env lacking InitTracker) a new episode could not be told
        from the next step of the last one: the executor refuses instead of guessing."""
        policy = chunk_executor(TaggingActor(), horizon=HORIZON, replan_every=2)
        env = EpisodeCounterEnv(3)
        with pytest.raises(KeyError, match=r"is_init.*InitTracker"):
            env.rollout(3, policy)

    def test_refuses_bad_replan_settings(self):
        with pytest.raises(ValueError, match=r"replan_every=5 must be in \[1, horizon=4\]"):
            chunk_executor(TaggingActor(), horizon=HORIZON, replan_every=5)
        with pytest.raises(ValueError, match="replan_every must be >= 1, got 0"):
            ChunkExecutor(TaggingActor(), replan_every=0)
        policy = ChunkExecutor(TaggingActor(), replan_every=HORIZON + 1)
        td = TensorDict({"observation": torch.zeros(1), "is_init": torch.tensor([True])})
        with pytest.raises(ValueError, match="replan_every=5 exceeds the chunk length 4"):
            policy(td)
