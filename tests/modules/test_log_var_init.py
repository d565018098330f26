"""``model_size.log_var_init``: where the untrained encoder's log-variance starts."""

from dataclasses import replace

import pytest
import torch

from dlam.modules import ModelConfig, build_encoder
from dlam.training import make_loss


def _state(config: ModelConfig, variant: str = "dlam", seed: int = 0) -> dict[str, torch.Tensor]:
    torch.manual_seed(seed)
    return make_loss(config, variant).state_dict()


@pytest.mark.parametrize("fusion", ["late", "early"])
@pytest.mark.parametrize("init", [-2.0, 0.5])
def test_untrained_log_var_is_the_init_on_random_inputs(tiny_config, fusion, init):
    config = replace(tiny_config, fusion=fusion, log_var_init=init)
    encoder = build_encoder(config, "dlam")
    frames = torch.rand(3, 4, 3, config.image_size, config.image_size)
    out = encoder.encode_pairs(frames, [(0, 1), (1, 3), (0, 3)])
    torch.testing.assert_close(out.log_var, torch.full_like(out.log_var, init))
    loc, log_var = encoder(frames[:, 0], frames[:, 2])
    torch.testing.assert_close(log_var, torch.full_like(log_var, init))
    assert loc.std() > 0  # the means still depend on the input


def test_the_default_keeps_the_initialisation(tiny_config):
    fields = tiny_config.to_dict()
    fields.pop("log_var_init")
    without = _state(ModelConfig.from_dict(fields))  # a config that does not name the field
    default = _state(replace(tiny_config, log_var_init=None))
    assert without.keys() == default.keys()
    for name, value in without.items():
        torch.testing.assert_close(default[name], value, rtol=0, atol=0, msg=name)


def test_only_the_log_var_half_of_the_output_layer_changes(tiny_config):
    default = _state(tiny_config)
    shifted = _state(replace(tiny_config, log_var_init=-2.0))
    d = tiny_config.latent_dim
    out_layer = [k for k in default if k.endswith("encoder.out.weight")]
    assert out_layer, "the encoder's output layer moved"
    for name, value in default.items():
        if name.endswith("encoder.out.weight") or name.endswith("encoder.out.bias"):
            torch.testing.assert_close(shifted[name][:d], value[:d], rtol=0, atol=0)
            expected = torch.full_like(value[d:], -2.0) if name.endswith("bias") else 0 * value[d:]
            torch.testing.assert_close(shifted[name][d:], expected, rtol=0, atol=0)
        else:  # no random numbers drawn: everything else is as without the option
            torch.testing.assert_close(shifted[name], value, rtol=0, atol=0, msg=name)


def test_the_log_var_still_learns(tiny_config):
    encoder = build_encoder(replace(tiny_config, log_var_init=-2.0), "dlam")
    frames = torch.rand(2, 2, 3, tiny_config.image_size, tiny_config.image_size)
    _, log_var = encoder(frames[:, 0], frames[:, 1])
    log_var.sum().backward()
    weight = encoder.encoder.out.weight.grad[tiny_config.latent_dim :]
    assert weight.abs().sum() > 0  # the zeroed weight gets a gradient


@pytest.mark.parametrize("init", [-10.0, 2.0, 3.0])
def test_outside_the_clip_is_refused(tiny_config, init):
    with pytest.raises(ValueError, match="strictly inside the clip bounds"):
        build_encoder(replace(tiny_config, log_var_init=init), "dlam")
