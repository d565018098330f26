"""dlam.envs.experts.noise: held Gaussian noise and the expert wrapper, against draws made here."""

from __future__ import annotations

import pytest
import torch
from tensordict import TensorDict
from tensordict.nn import TensorDictModuleBase

from dlam.envs.experts.noise import HeldGaussianNoise, NoisyExpert
from dlam.keys import ACTION_KEY


def _draws(seed: int, count: int, shape: tuple[int, ...]) -> list[torch.Tensor]:
    generator = torch.Generator().manual_seed(seed)
    return [torch.randn(shape, generator=generator) for _ in range(count)]


class TestHeldGaussianNoise:
    def test_each_draw_is_held_for_its_steps(self) -> None:
        noise = HeldGaussianNoise(0.3, hold_steps=3, seed=5)
        got = [noise(torch.Size([4])) for _ in range(7)]
        first, second, third = (0.3 * d for d in _draws(5, 3, (4,)))
        for call, expected in zip(got, [first] * 3 + [second] * 3 + [third], strict=True):
            torch.testing.assert_close(call, expected, rtol=0, atol=0)

    def test_white_noise_renews_every_call(self) -> None:
        noise = HeldGaussianNoise(1.0, seed=2)
        got = torch.stack([noise(torch.Size([2])) for _ in range(3)])
        torch.testing.assert_close(got, torch.stack(_draws(2, 3, (2,))), rtol=0, atol=0)

    def test_per_dimension_std_leaves_zero_dimensions_alone(self) -> None:
        noise = HeldGaussianNoise([0.1, 0.1, 0.1, 0, 0, 0, 0], seed=0)
        sample = noise(torch.Size([5, 7]))
        assert (sample[:, 3:] == 0).all() and (sample[:, :3] != 0).all()
        (draw,) = _draws(0, 1, (5, 7))
        torch.testing.assert_close(sample[:, :3], 0.1 * draw[:, :3])

    def test_a_new_shape_renews_the_draw_and_reset_repeats(self) -> None:
        noise = HeldGaussianNoise(1.0, hold_steps=10, seed=4)
        a = noise(torch.Size([3]))
        b = noise(torch.Size([2, 3]))
        assert b.shape == (2, 3)
        torch.testing.assert_close(b, _second(4), rtol=0, atol=0)
        noise.reset()
        torch.testing.assert_close(noise(torch.Size([3])), a, rtol=0, atol=0)
        noise.reset(seed=9)
        torch.testing.assert_close(noise(torch.Size([3])), _draws(9, 1, (3,))[0], rtol=0, atol=0)

    def test_active_only_with_a_positive_std(self) -> None:
        assert not HeldGaussianNoise(0.0).active
        assert not HeldGaussianNoise([0.0, 0.0]).active
        assert HeldGaussianNoise([0.0, 0.2]).active

    @pytest.mark.parametrize(
        ("std", "hold", "match"),
        [
            (-0.1, 1, "non-negative"),
            ([0.1, -1.0], 1, "non-negative"),
            (0.1, 0, "at least 1"),
            ([[0.1]], 1, "a number or a list"),
        ],
    )
    def test_bad_arguments(self, std, hold, match) -> None:
        with pytest.raises(ValueError, match=match):
            HeldGaussianNoise(std, hold_steps=hold)


def _second(seed: int) -> torch.Tensor:
    """The second draw of a generator, of shape [2, 3], after a first of shape [3]."""
    generator = torch.Generator().manual_seed(seed)
    torch.randn((3,), generator=generator)
    return torch.randn((2, 3), generator=generator)


class _ConstantExpert(TensorDictModuleBase):
    def __init__(self, action: torch.Tensor) -> None:
        super().__init__()
        self.action = action
        self.in_keys = ["observation"]
        self.out_keys = [ACTION_KEY]

    def forward(self, tensordict):
        return tensordict.set(ACTION_KEY, self.action.expand(*tensordict.batch_size, -1).clone())


class TestNoisyExpert:
    def test_adds_the_noise_then_clips(self) -> None:
        clean = torch.tensor([0.9, -0.2, 0.0])
        expert = NoisyExpert(_ConstantExpert(clean), HeldGaussianNoise(0.5, hold_steps=2, seed=1))
        assert expert.in_keys == ["observation"] and expert.out_keys == [ACTION_KEY]
        first, second = _draws(1, 2, (4, 3))
        for expected_draw in (first, first, second):
            td = expert(TensorDict({"observation": torch.zeros(4, 1)}, batch_size=[4]))
            expected = (clean + 0.5 * expected_draw).clamp(-1.0, 1.0)
            torch.testing.assert_close(td[ACTION_KEY], expected, rtol=0, atol=0)
        assert (td[ACTION_KEY].abs() <= 1.0).all()
