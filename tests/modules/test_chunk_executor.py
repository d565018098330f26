"""ChunkExecutor: one action of the queued chunk per step, re-planning every ``replan_every``
steps and at every reset, so no action of an episode comes from the previous episode's chunk."""

from __future__ import annotations

import pytest
import torch
from tensordict import TensorDict, TensorDictBase
from tensordict.nn import TensorDictModuleBase
from torchrl.data import Bounded, Composite, Unbounded
from torchrl.envs import EnvBase, InitTracker, TransformedEnv

from dlam.keys import ACTION_CHUNK_KEY
from dlam.modules import ChunkExecutor, chunk_executor

HORIZON, ACTION_DIM = 4, 3


class TaggingActor(TensorDictModuleBase):
    """Writes chunks ``[H, 3]`` whose step ``h`` is ``(observed episode id, call index, h)``."""

    def __init__(self) -> None:
        super().__init__()
        self.in_keys, self.out_keys = ["observation"], [ACTION_CHUNK_KEY]
        self.calls = 0

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        steps = torch.arange(HORIZON, dtype=torch.float32)
        episode = tensordict["observation"][0].expand(HORIZON)
        call = torch.full((HORIZON,), float(self.calls))
        tensordict.set(ACTION_CHUNK_KEY, torch.stack([episode, call, steps], dim=-1))
        self.calls += 1
        return tensordict


class EpisodeCounterEnv(EnvBase):
    """Observes the index of its current episode (counted from 0 at the first reset); an
    episode is done after ``length`` steps."""

    def __init__(self, length: int) -> None:
        super().__init__(batch_size=torch.Size([]))
        self.length = length
        self.episode, self.t = -1, 0
        self.observation_spec = Composite(observation=Unbounded(shape=(1,)))
        self.action_spec = Bounded(-1e6, 1e6, shape=(ACTION_DIM,))
        self.reward_spec = Unbounded(shape=(1,))

    def _reset(self, tensordict: TensorDictBase | None) -> TensorDict:
        self.episode, self.t = self.episode + 1, 0
        return TensorDict({"observation": torch.tensor([float(self.episode)])})

    def _step(self, tensordict: TensorDictBase) -> TensorDict:
        self.t += 1
        done = torch.tensor([self.t >= self.length])
        return TensorDict(
            {
                "observation": torch.tensor([float(self.episode)]),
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
