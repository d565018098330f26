"""Settable keys of FlowMatchingActor (and the FlowMatchingLoss and ChunkExecutor that follow
them): defaults are dlam.keys', renamed keys are read and written."""

from __future__ import annotations

import pytest
import torch
from policy_helpers import VIEWS, actor_config
from test_flow_actor import observation

import dlam.keys as K
from dlam.modules import FlowMatchingActor, chunk_executor
from dlam.objectives import FlowMatchingLoss

#: Every default key of the actor → the key it is renamed to in these tests.
RENAMED: dict = {
    K.image_key(VIEWS[0]): "front",
    K.image_key(VIEWS[1]): ("cams", "wrist"),
    K.STATE_KEY: "proprio",
    K.INSTRUCTION_KEY: "task",
    K.ACTION_CHUNK_KEY: "plan",
    K.generated_latent_key(VIEWS[0]): ("gen", VIEWS[0]),
    K.generated_latent_key(VIEWS[1]): ("gen", VIEWS[1]),
}


def renamed_actor(actor: FlowMatchingActor) -> FlowMatchingActor:
    return actor.set_keys(
        image={VIEWS[0]: "front", VIEWS[1]: ("cams", "wrist")},
        state="proprio",
        instruction="task",
        action_chunk="plan",
        generated_latent="gen",
    )


def rename(td):
    """The same entries, every actor input under its renamed key."""
    out = td.empty()
    for key in td.keys(include_nested=True, leaves_only=True):
        out.set(RENAMED.get(key, key), td.get(key))
    out.set("task", td.get(K.INSTRUCTION_KEY))  # a non-tensor leaf: not among leaves_only keys
    return out


class TestActorKeys:
    def test_defaults_are_the_canonical_keys(self):
        actor = FlowMatchingActor(actor_config())
        keys = actor.tensor_keys
        assert keys.image == K.IMAGE_KEY and keys.state == K.STATE_KEY
        assert keys.instruction == K.INSTRUCTION_KEY and keys.action_chunk == K.ACTION_CHUNK_KEY
        assert [actor.image_key(v) for v in VIEWS] == [K.image_key(v) for v in VIEWS]
        assert [actor.generated_latent_key(v) for v in VIEWS] == [
            K.generated_latent_key(v) for v in VIEWS
        ]
        assert actor.in_keys == [*map(K.image_key, VIEWS), K.INSTRUCTION_KEY, K.STATE_KEY]
        assert actor.out_keys == [K.ACTION_CHUNK_KEY, *map(K.generated_latent_key, VIEWS)]

    def test_renamed_keys_are_read_and_written(self):
        torch.manual_seed(0)
        actor = FlowMatchingActor(actor_config())
        obs = observation(2)
        torch.manual_seed(1)
        expected = actor(obs.clone())
        renamed_actor(actor)
        assert actor.in_keys == ["front", ("cams", "wrist"), "task", "proprio"]
        assert actor.out_keys == ["plan", ("gen", VIEWS[0]), ("gen", VIEWS[1])]
        torch.manual_seed(1)
        out = actor(rename(obs))
        # same weights, inputs and noise: the renamed actor generates the same chunks
        torch.testing.assert_close(out["plan"], expected[K.ACTION_CHUNK_KEY])
        for v in VIEWS:
            torch.testing.assert_close(out["gen", v], expected[K.generated_latent_key(v)])
        assert K.ACTION_CHUNK_KEY[0] not in out.keys()
        # the inputs really come from the renamed keys: another state changes the chunk
        other = rename(obs)
        other["proprio"] = other["proprio"] + 3.0
        torch.manual_seed(1)
        assert not torch.allclose(actor(other)["plan"], out["plan"])
        with pytest.raises(KeyError, match=r"view 'corner2' at 'front'"):
            actor(obs.clone())

    def test_none_restores_a_default_and_bad_names_are_refused(self):
        actor = renamed_actor(FlowMatchingActor(actor_config()))
        actor.set_keys(image=None, action_chunk=None)
        assert actor.image_key(VIEWS[0]) == K.image_key(VIEWS[0])
        assert actor.out_keys[0] == K.ACTION_CHUNK_KEY
        with pytest.raises(ValueError, match=r"'pixels' is not an accepted key.*'image'"):
            actor.set_keys(pixels="x")
        with pytest.raises(ValueError, match=r"missing \['gripperPOV'\], unknown \['top'\]"):
            actor.set_keys(image={VIEWS[0]: "a", "top": "b"})
        with pytest.raises(ValueError, match="'state' takes one key"):
            actor.set_keys(state={"a": "b"})

    def test_executor_and_loss_follow_the_actor(self):
        torch.manual_seed(0)
        actor = FlowMatchingActor(actor_config())
        batch = observation(2)
        batch.set(K.ACTION_CHUNK_KEY, torch.rand(2, 3, 4) * 2 - 1)
        for v in VIEWS:
            batch.set(K.latent_target_key(v), torch.randn(2, 3, 2, 4))
        torch.manual_seed(2)
        expected = FlowMatchingLoss(actor)(batch.clone())
        renamed_actor(actor)
        loss = FlowMatchingLoss(actor)
        assert loss.tensor_keys.action_chunk == "plan"
        assert loss.in_keys[:5] == [*actor.in_keys, "plan"]
        torch.manual_seed(2)
        out = loss(rename(batch))
        for name in ("loss_action", *(f"loss_latent_{v}" for v in VIEWS)):
            torch.testing.assert_close(out[name], expected[name])

        policy = chunk_executor(actor, horizon=3, replan_every=2)
        td = rename(observation(2))
        td.set("is_init", torch.ones(2, 1, dtype=torch.bool))
        td = policy(td)
        torch.testing.assert_close(td["action"], td["plan"][:, 0])
