"""TripletEncoder / TripletDecoder: configurable keys, leading batch dims, replay buffers."""

import pytest
import torch
from tensordict import TensorDict
from torchrl.data import LazyTensorStorage, PrioritizedSampler, TensorDictReplayBuffer
from torchrl.data.replay_buffers.samplers import prioritized

from dlam.data.synthetic import make_sprite_video, sample_sprite_triplets
from dlam.keys import EPISODE_KEY, GAP_KEY, INDEX_KEY, PIXELS_KEY, loc_key, log_var_key, recon_key
from dlam.modules import TripletDecoder, TripletEncoder, build_model, encoder_out_keys

PAIRS = ("ab", "bc", "ac", "ba")


def triplets(b: int = 6, size: int = 16) -> TensorDict:
    pixels = torch.randint(0, 256, (b, 3, 3, size, size), dtype=torch.uint8)
    return TensorDict({PIXELS_KEY: pixels}, [b])


class TestTripletEncoder:
    def test_renamed_out_keys_are_the_keys_written(self, tiny_config):
        encoder, _ = build_model(tiny_config, "dlam")
        renamed = [("post", p, kind) for p in PAIRS for kind in ("mu", "lv")]
        module = TripletEncoder(encoder, pixels_key="obs", out_keys=renamed)
        data = triplets()
        out = module(TensorDict({"obs": data[PIXELS_KEY]}, [6]))
        written = set(out.keys(include_nested=True, leaves_only=True)) - {"obs"}
        assert written == set(renamed)
        reference = TripletEncoder(encoder)(data)
        for pair in PAIRS:
            torch.testing.assert_close(out["post", pair, "mu"], reference[loc_key(pair)])
            torch.testing.assert_close(out["post", pair, "lv"], reference[log_var_key(pair)])

    def test_out_keys_of_the_wrong_length_are_refused(self, tiny_config):
        encoder, _ = build_model(tiny_config, "dlam")
        with pytest.raises(ValueError, match="must list 8 keys"):
            TripletEncoder(encoder, out_keys=["a", "b"])

    def test_quantizing_encoder_default_keys(self, tiny_config):
        tiny_config.quantize = True
        encoder, _ = build_model(tiny_config, "lam")
        module = TripletEncoder(encoder, pairs=("ab",))
        assert module.out_keys == encoder_out_keys(("ab",), quantized=True)
        assert len(module.out_keys) == 4

    def test_leading_batch_dims_match_the_flat_batch(self, tiny_config):
        encoder, _ = build_model(tiny_config, "dlam")
        module = TripletEncoder(encoder)
        flat = triplets(6)
        nested = module(flat.reshape(2, 3).clone())
        flat = module(flat)
        for pair in PAIRS:
            assert nested[loc_key(pair)].shape == (2, 3, 2, 4)
            torch.testing.assert_close(nested[loc_key(pair)].reshape(6, 2, 4), flat[loc_key(pair)])
            torch.testing.assert_close(
                nested[log_var_key(pair)].reshape(6, 2, 4), flat[log_var_key(pair)]
            )


class TestTripletDecoder:
    def test_renamed_keys_are_read_and_written(self, tiny_config):
        encoder, decoder = build_model(tiny_config, "dlam")
        torch.nn.init.normal_(decoder.to_pixels.weight)  # the zero-initialised output hides inputs
        data = TripletEncoder(encoder)(triplets())
        renamed_in = ["frames", *(("mu", p) for p in ("ab", "bc", "ac"))]
        renamed_out = [("rec", p) for p in ("ab", "bc", "ac")]
        module = TripletDecoder(decoder, in_keys=renamed_in, out_keys=renamed_out)
        source = TensorDict({"frames": data[PIXELS_KEY]}, [6])
        for pair in ("ab", "bc", "ac"):
            source["mu", pair] = data[loc_key(pair)]
        out = module(source)
        reference = TripletDecoder(decoder)(data)
        assert set(out.keys(include_nested=True, leaves_only=True)) == {
            *renamed_in,
            *renamed_out,
        }
        for pair in ("ab", "bc", "ac"):
            torch.testing.assert_close(out["rec", pair], reference[recon_key(pair)])

    def test_leading_batch_dims_match_the_flat_batch(self, tiny_config):
        encoder, decoder = build_model(tiny_config, "dlam")
        torch.nn.init.normal_(decoder.to_pixels.weight)
        flat = TripletEncoder(encoder)(triplets(6))
        module = TripletDecoder(decoder)
        nested = module(flat.reshape(2, 3).clone())
        flat = module(flat)
        for pair in ("ab", "bc", "ac"):
            assert nested[recon_key(pair)].shape == (2, 3, 3, 16, 16)
            torch.testing.assert_close(
                nested[recon_key(pair)].reshape(6, 3, 16, 16), flat[recon_key(pair)]
            )


class _ArrayTree:
    """A flat-array stand-in for torchrl's C++ segment trees (the same operations, in O(N)),
    for installs whose ``torchrl._torchrl`` extension does not load."""

    def __init__(self, capacity: int, *, minimum: bool) -> None:
        fill = float("inf") if minimum else 0.0
        self.values = torch.full((capacity,), fill, dtype=torch.float64)
        self.minimum = minimum

    def __setitem__(self, index, value) -> None:
        index = torch.as_tensor(index).long().reshape(-1)
        value = torch.as_tensor(value, dtype=torch.float64).reshape(-1).expand(index.shape)
        for i, v in zip(index.tolist(), value.tolist(), strict=True):
            self.values[i] = v

    def __getitem__(self, index) -> torch.Tensor:
        return self.values[torch.as_tensor(index).long()]

    def query(self, left: int, right: int) -> float:
        window = self.values[left:right]
        return float(window.min() if self.minimum else window.sum())

    def scan_lower_bound(self, mass) -> torch.Tensor:
        """The first index whose prefix sum exceeds each mass."""
        mass = torch.as_tensor(mass, dtype=torch.float64)
        return torch.searchsorted(self.values.cumsum(0), mass, right=True)


@pytest.fixture
def segment_trees(monkeypatch: pytest.MonkeyPatch) -> None:
    """torchrl's segment trees, or :class:`_ArrayTree` where its C++ extension is missing."""
    if prioritized.SumSegmentTreeFp32 is not None:
        return
    for name in ("SumSegmentTreeFp32", "SumSegmentTreeFp64"):
        monkeypatch.setattr(prioritized, name, lambda n: _ArrayTree(n, minimum=False))
    for name in ("MinSegmentTreeFp32", "MinSegmentTreeFp64"):
        monkeypatch.setattr(prioritized, name, lambda n: _ArrayTree(n, minimum=True))


@pytest.mark.usefixtures("segment_trees")
class TestTripletsInAReplayBuffer:
    def test_frame_index_survives_a_prioritized_buffer(self, tiny_config):
        video = make_sprite_video(4, 40, image_size=16, sprite_size=4, seed=0)
        data = sample_sprite_triplets(video, 12, 5, generator=torch.Generator().manual_seed(0))
        frame_index = data[INDEX_KEY].clone()
        # The frame indices must differ from the storage positions 0..11 for the test to bite.
        assert not torch.equal(frame_index, torch.arange(12))
        sampler = PrioritizedSampler(12, alpha=0.7, beta=0.5, eps=1e-6)
        buffer = TensorDictReplayBuffer(
            storage=LazyTensorStorage(12),
            sampler=sampler,
            batch_size=5,
            priority_key="priority",
            generator=torch.Generator().manual_seed(0),
        )
        buffer.extend(data)
        batch = buffer.sample()
        position = batch["index"]
        assert INDEX_KEY != "index"
        torch.testing.assert_close(batch[INDEX_KEY], frame_index[position])
        torch.testing.assert_close(batch[EPISODE_KEY], data[EPISODE_KEY][position])
        torch.testing.assert_close(batch[GAP_KEY], data[GAP_KEY][position])
        assert torch.equal(batch[PIXELS_KEY], data[PIXELS_KEY][position])

        encoder, _ = build_model(tiny_config, "dlam")
        loc = TripletEncoder(encoder)(batch.clone())[loc_key("ab")]
        priority = loc.detach().pow(2).flatten(1).mean(-1) + 0.1
        batch.set("priority", priority)
        buffer.update_tensordict_priority(batch)
        # Items drawn once (one sampled twice gets one of its two priorities).
        once = torch.tensor([(position == i).sum() == 1 for i in position])
        assert once.any()
        expected = (priority[once].double() + 1e-6) ** 0.7
        stored = [float(sampler._sum_tree[int(i)]) for i in position[once]]
        stored = torch.tensor(stored, dtype=torch.float64)
        torch.testing.assert_close(stored, expected, rtol=1e-5, atol=0)
        torch.testing.assert_close(batch[INDEX_KEY], frame_index[position])
