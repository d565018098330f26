"""The scripted MetaWorld experts as a TensorDict policy: success, noise, batching, collector."""

from __future__ import annotations

import pytest
import torch
from tensordict import TensorDict
from tensordict.nn import TensorDictModuleBase
from torchrl.collectors import Collector

from dlam.envs import FULL_STATE_KEY, METAWORLD_PRESETS, make_metaworld_env
from dlam.envs.experts import MetaWorldExpertPolicy
from dlam.keys import ACTION_KEY, SUCCESS_KEY, image_key

pytestmark = pytest.mark.mujoco

ALAM_STEPS = METAWORLD_PRESETS["alam"]["max_episode_steps"]


def observations(*batch: int) -> TensorDict:
    """Plausible 39-dim observations (hand near its start, goal elsewhere)."""
    full_state = torch.zeros(*batch, 39)
    full_state[..., :3] = torch.tensor([0.0, 0.6, 0.2])
    full_state[..., -3:] = torch.tensor([0.1, 0.8, 0.1])
    return TensorDict({FULL_STATE_KEY: full_state}, batch_size=batch)


class TestMetaWorldExpertPolicy:
    @pytest.mark.parametrize("task", ["reach", "button-press", "drawer-close"])
    def test_expert_succeeds_within_the_protocol_limit(self, task: str) -> None:
        env = make_metaworld_env(
            task, render=False, max_episode_steps=ALAM_STEPS, terminate_on_success=True
        )
        td = env.rollout(ALAM_STEPS, MetaWorldExpertPolicy(task))
        assert td["next", SUCCESS_KEY][-1].item() and td["next", "terminated"][-1].item()
        assert td.shape[0] < ALAM_STEPS
        env.close()

    def test_rollout_with_cameras_and_noise(self) -> None:
        env = make_metaworld_env("reach", cameras=["corner2"], resolution=32)
        td = env.rollout(5, MetaWorldExpertPolicy("reach", noise_std=0.5, seed=1))
        assert td[ACTION_KEY].dtype == torch.float32 and td[ACTION_KEY].shape == (5, 4)
        assert td[ACTION_KEY].abs().max() <= 1.0
        assert td["next"][image_key("corner2")].shape == (5, 3, 32, 32)
        env.close()

    def test_noise_is_seeded_and_clipped(self) -> None:
        clean = MetaWorldExpertPolicy("reach")(observations(64))[ACTION_KEY]
        noisy = [MetaWorldExpertPolicy("reach", noise_std=0.3, seed=s) for s in (7, 7, 8)]
        actions = [policy(observations(64))[ACTION_KEY] for policy in noisy]
        torch.testing.assert_close(actions[0], actions[1])
        assert not torch.equal(actions[0], actions[2])
        assert not torch.equal(actions[0], clean)
        assert all(a.abs().max() <= 1.0 for a in [clean, *actions])
        noisy[0].reset_noise()
        torch.testing.assert_close(noisy[0](observations(64))[ACTION_KEY], actions[0])

    def test_held_noise_is_renewed_every_hold_steps(self) -> None:
        obs = observations(64)
        clean = MetaWorldExpertPolicy("reach")(obs.clone())[ACTION_KEY]
        held = MetaWorldExpertPolicy("reach", noise_std=0.05, noise_hold_steps=3, seed=7)
        actions = [held(obs.clone())[ACTION_KEY] for _ in range(7)]
        # one draw per block of three calls: equal inside a block, different across blocks
        for block in (actions[0:3], actions[3:6]):
            for action in block[1:]:
                torch.testing.assert_close(action, block[0])
        assert not torch.equal(actions[2], actions[3]) and not torch.equal(actions[5], actions[6])
        # the first draw is the white-noise policy's first draw, from the same generator
        white = MetaWorldExpertPolicy("reach", noise_std=0.05, seed=7)(obs.clone())[ACTION_KEY]
        torch.testing.assert_close(actions[0], white)
        assert not torch.equal(actions[0], clean)
        held.reset_noise()
        torch.testing.assert_close(held(obs.clone())[ACTION_KEY], actions[0])

    def test_any_batch_shape(self) -> None:
        policy = MetaWorldExpertPolicy("reach-v3")
        assert isinstance(policy, TensorDictModuleBase)
        batched = policy(observations(2, 3))[ACTION_KEY]
        single = policy(observations())[ACTION_KEY]
        assert batched.shape == (2, 3, 4) and single.shape == (4,)
        torch.testing.assert_close(batched[1, 2], single)

    def test_collector(self) -> None:
        env = make_metaworld_env("drawer-close", render=False)
        collector = Collector(
            env,
            MetaWorldExpertPolicy("drawer-close"),
            frames_per_batch=20,
            total_frames=40,
            auto_register_policy_transforms=False,
        )
        batches = list(collector)
        collector.shutdown()
        assert [batch.numel() for batch in batches] == [20, 20]
        assert all(batch[ACTION_KEY].dtype == torch.float32 for batch in batches)

    def test_bad_arguments(self) -> None:
        with pytest.raises(ValueError, match="Unknown MetaWorld task 'reech'"):
            MetaWorldExpertPolicy("reech")
        with pytest.raises(ValueError, match="noise_std must be non-negative"):
            MetaWorldExpertPolicy("reach", noise_std=-1.0)
        with pytest.raises(ValueError, match="noise_hold_steps must be at least 1"):
            MetaWorldExpertPolicy("reach", noise_std=0.1, noise_hold_steps=0)
