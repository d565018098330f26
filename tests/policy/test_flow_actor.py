"""FlowMatchingActor: keys and shapes, block-causal masking, instruction table, chunk executor."""

from __future__ import annotations

import pytest
import torch
from policy_helpers import ACTION_DIM, RES, STATE_DIM, VIEWS, actor_config
from tensordict import NonTensorStack, TensorDict

from dlam.keys import ACTION_CHUNK_KEY, INSTRUCTION_KEY, STATE_KEY, image_key
from dlam.modules import FlowMatchingActor, block_causal_mask, chunk_executor, generated_latent_key


def observation(batch: int | None = 2, text: str = "Reach the goal position.") -> TensorDict:
    shape = [] if batch is None else [batch]
    td = TensorDict(
        {
            **{
                image_key(v): torch.randint(0, 256, (*shape, 3, RES, RES), dtype=torch.uint8)
                for v in VIEWS
            },
            STATE_KEY: torch.randn(*shape, STATE_DIM),
        },
        shape,
    )
    if batch is None:
        td.set_non_tensor(INSTRUCTION_KEY, text)
    else:
        td.set(INSTRUCTION_KEY, NonTensorStack(*([text] * batch), batch_size=[batch]))
    return td


class TestBlockCausalMask:
    def test_hand_mask(self):
        mask = block_causal_mask(2, 2, 2)
        c, s0, s1 = [0, 1], [2, 3], [4, 5]
        expected = torch.zeros(6, 6, dtype=torch.bool)
        for q in c:
            expected[q, c] = True
        for q in s0:
            expected[q, c + s0] = True
        for q in s1:
            expected[q, c + s0 + s1] = True
        assert torch.equal(mask, expected)

    def test_full_mask(self):
        mask = block_causal_mask(2, 2, 2, causal=False)
        assert mask[2:].all() and mask[:2, :2].all() and not mask[:2, 2:].any()


class TestFlowMatchingActor:
    @pytest.mark.parametrize("latent_tokens", ["flat", "per_latent"])
    @pytest.mark.parametrize("image_encoder", ["cnn", "patch"])
    def test_keys_and_shapes(self, latent_tokens, image_encoder):
        cfg = actor_config(latent_tokens=latent_tokens, image_encoder=image_encoder, patch_size=8)
        actor = FlowMatchingActor(cfg)
        out = actor(observation(2))
        assert out[ACTION_CHUNK_KEY].shape == (2, cfg.horizon, ACTION_DIM)
        assert out[ACTION_CHUNK_KEY].abs().max() <= 1.0
        for v in VIEWS:
            assert out[generated_latent_key(v)].shape == (2, cfg.horizon, 2, 4)
        assert actor.out_keys == [ACTION_CHUNK_KEY, *(generated_latent_key(v) for v in VIEWS)]
        single = actor(observation(None))
        assert single[ACTION_CHUNK_KEY].shape == (cfg.horizon, ACTION_DIM)

    def test_action_only(self):
        actor = FlowMatchingActor(actor_config(latent_views=()))
        out = actor(observation(2))
        assert actor.latent_views == () and actor.tokens_per_step == 1
        assert "latent" not in out["vla_action"].keys()

    @pytest.mark.parametrize(("attention", "leaks"), [("block_causal", False), ("full", True)])
    def test_later_steps_do_not_reach_earlier_ones(self, attention, leaks):
        actor = FlowMatchingActor(actor_config(attention=attention)).eval()
        cond = actor.condition(observation(1))
        action = torch.randn(1, 3, ACTION_DIM)
        latents = {v: torch.randn(1, 3, 2, 4) for v in VIEWS}
        tau = torch.full((1,), 0.5)
        va, vl = actor.velocity(cond, action, latents, tau)
        action2 = action.clone()
        action2[:, 2] += 5.0
        latents2 = {v: z.clone() for v, z in latents.items()}
        latents2[VIEWS[0]][:, 2] += 5.0
        vb, vm = actor.velocity(cond, action2, latents2, tau)
        same = torch.allclose(va[:, :2], vb[:, :2]) and torch.allclose(
            vl[VIEWS[1]][:, :2], vm[VIEWS[1]][:, :2]
        )
        assert same != leaks
        assert not torch.allclose(va[:, 2], vb[:, 2])

    def test_unknown_instruction_and_bad_shapes(self):
        actor = FlowMatchingActor(actor_config())
        with pytest.raises(KeyError, match="unknown language instruction 'fly away'"):
            actor(observation(2, "fly away"))
        td = observation(2)
        td.set(image_key(VIEWS[0]), torch.zeros(2, 3, 8, 8, dtype=torch.uint8))
        with pytest.raises(ValueError, match=r"expected \[B, 3, 16, 16\]"):
            actor(td)
        with pytest.raises(ValueError, match="latent_views"):
            actor_config(latent_views=("topview",))

    def test_chunk_executor_replans(self):
        actor = FlowMatchingActor(actor_config(horizon=3))
        calls = []
        original = actor.generate
        actor.generate = lambda td, **kw: calls.append(1) or original(td, **kw)
        policy = chunk_executor(actor, horizon=3, replan_every=2)
        td = observation(None)
        td.set("is_init", torch.ones(1, dtype=torch.bool))
        td = policy(td)
        chunk = td[ACTION_CHUNK_KEY].clone()
        torch.testing.assert_close(td["action"], chunk[0])
        td.set("is_init", torch.zeros(1, dtype=torch.bool))
        td = policy(td)
        torch.testing.assert_close(td["action"], chunk[1])
        assert len(calls) == 1
        policy(td)
        assert len(calls) == 2
        with pytest.raises(ValueError, match="replan_every"):
            chunk_executor(actor, horizon=3, replan_every=4)


@pytest.mark.parametrize("attention", ["block_causal", "full"])
def test_cached_conditioning_matches_the_full_pass(attention):
    actor = FlowMatchingActor(actor_config(attention=attention, depth=2)).eval()
    cond = actor.condition(observation(2))
    action = torch.randn(2, 3, ACTION_DIM)
    latents = {v: torch.randn(2, 3, 2, 4) for v in VIEWS}
    tau = torch.tensor([0.3, 0.9])
    full = actor.velocity(cond, action, latents, tau)
    cached = actor.velocity_cached(actor.condition_cache(cond), action, latents, tau)
    torch.testing.assert_close(cached[0], full[0], rtol=1e-4, atol=1e-5)
    for v in VIEWS:
        torch.testing.assert_close(cached[1][v], full[1][v], rtol=1e-4, atol=1e-5)


@pytest.mark.parametrize("bf16", [False, pytest.param(True, marks=pytest.mark.slow)])
def test_compiled_actor_generates_the_eager_chunk(bf16):
    """compile_for_inference changes how, not what: with the same weights and noise the
    compiled actor's chunk equals the eager one (bf16: within bf16 rounding)."""
    torch.manual_seed(0)
    eager = FlowMatchingActor(actor_config(depth=1)).eval()
    compiled = FlowMatchingActor(actor_config(depth=1)).eval()
    compiled.load_state_dict(eager.state_dict())
    compiled.compile_for_inference()
    td = observation(2)
    with torch.no_grad(), torch.autocast("cpu", dtype=torch.bfloat16, enabled=bf16):
        chunks = [
            actor.generate(td, generator=torch.Generator().manual_seed(3))
            for actor in (eager, compiled)
        ]
    tolerance = {"rtol": 5e-2, "atol": 5e-2} if bf16 else {"rtol": 1e-4, "atol": 1e-5}
    torch.testing.assert_close(chunks[1][0], chunks[0][0], **tolerance)
    for view in VIEWS:
        torch.testing.assert_close(chunks[1][1][view], chunks[0][1][view], **tolerance)
