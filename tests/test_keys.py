"""dlam.keys: the key helpers build the documented nested keys, and the modules that defined
keys before keep naming the same objects."""

from __future__ import annotations

import pytest

from dlam import keys


@pytest.mark.parametrize(
    ("key", "expected"),
    [
        (keys.code_key("ab"), ("latent", "ab", "code")),
        (keys.vq_loss_key("ab"), ("latent", "ab", "vq_loss")),
        (keys.frame_window_key("corner2"), ("frame_window", "corner2")),
        (keys.generated_latent_key("corner2"), ("vla_action", "latent", "corner2")),
        (keys.latent_target_key("corner2"), ("latent_target", "corner2")),
    ],
)
def test_key_helpers(key: tuple[str, ...], expected: tuple[str, ...]) -> None:
    assert key == expected


def test_keys_named_where_they_were_defined() -> None:
    import dlam.envs.libero as libero
    import dlam.envs.metaworld as metaworld
    import dlam.envs.robosuite as robosuite
    import dlam.modules.flow_actor as flow_actor

    assert metaworld.FULL_STATE_KEY is keys.FULL_STATE_KEY
    assert robosuite.OBJECT_STATE_KEY is keys.OBJECT_STATE_KEY
    assert libero.OBJECT_POSE_KEY is keys.OBJECT_POSE_KEY
    assert libero.OBJECT_GRASPED_KEY is keys.OBJECT_GRASPED_KEY
    assert flow_actor.generated_latent_key is keys.generated_latent_key
