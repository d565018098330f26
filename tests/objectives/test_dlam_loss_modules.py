"""DLAMLoss as a TorchRL loss: user modules, functional parameters and targets, keys, reduction."""

import copy

import pytest
import torch
from safetensors.torch import load_model, save_model
from tensordict import TensorDict
from tensordict.nn import TensorDictModule
from tiny_model import randomise_decoder_output
from torch import nn
from torch.utils.flop_counter import FlopCounterMode
from torchrl.objectives import SoftUpdate

from dlam.keys import FORWARD_PAIRS, PAIR_FRAMES, PAIRS, loc_key, log_var_key, recon_key
from dlam.modules import TripletEncoder, build_model
from dlam.objectives import DLAMLoss

K, D, SIZE = 2, 4, 16


def batch(b: int = 3, key: str = "pixels") -> TensorDict:
    pixels = torch.randint(0, 256, (b, 3, 3, SIZE, SIZE), dtype=torch.uint8)
    return TensorDict({key: pixels}, [b])


class PairConvEncoder(nn.Module):
    """A user's encoder: one strided conv over each channel-stacked pair, then a linear head.

    Shape: pixels uint8 ``[B, 3, 3, H, W]`` → (loc, log_var) ``[B, K, d]`` per pair of ``PAIRS``.
    """

    def __init__(self) -> None:
        super().__init__()
        self.conv = nn.Conv2d(6, 8, kernel_size=4, stride=4)
        self.head = nn.Linear(8 * (SIZE // 4) ** 2, 2 * K * D)

    def forward(self, pixels: torch.Tensor) -> tuple[torch.Tensor, ...]:
        frames = pixels.float() / 255
        outputs: list[torch.Tensor] = []
        for pair in PAIRS:
            source, target = PAIR_FRAMES[pair]
            features = torch.tanh(self.conv(torch.cat([frames[:, source], frames[:, target]], 1)))
            loc, raw = self.head(features.flatten(1)).view(-1, 2, K, D).unbind(1)
            outputs += [loc, raw.clamp(-10.0, 2.0)]
        return tuple(outputs)


class LinearDecoder(nn.Module):
    """A user's decoder: the source frame plus a linear map of the mean.

    Shape: pixels ``[B, 3, 3, H, W]``, loc ``[B, K, d]`` x 3 → recon ``[B, 3, H, W]`` x 3.
    """

    def __init__(self) -> None:
        super().__init__()
        self.proj = nn.Linear(K * D, 3 * SIZE * SIZE)

    def forward(self, pixels: torch.Tensor, *locs: torch.Tensor) -> tuple[torch.Tensor, ...]:
        frames = pixels.float() / 255
        return tuple(
            frames[:, PAIR_FRAMES[pair][0]] + self.proj(loc.flatten(1)).view(-1, 3, SIZE, SIZE)
            for pair, loc in zip(FORWARD_PAIRS, locs, strict=True)
        )


def user_encoder() -> TensorDictModule:
    out_keys = [key for p in PAIRS for key in (loc_key(p), log_var_key(p))]
    return TensorDictModule(PairConvEncoder(), in_keys=["pixels"], out_keys=out_keys)


def user_decoder() -> TensorDictModule:
    return TensorDictModule(
        LinearDecoder(),
        in_keys=["pixels", *(loc_key(p) for p in FORWARD_PAIRS)],
        out_keys=[recon_key(p) for p in FORWARD_PAIRS],
    )


class TestUserModules:
    @pytest.mark.parametrize("decoder_kind", ["user", "dlam"])
    def test_a_user_encoder_trains(self, decoder_kind, tiny_config):
        encoder = user_encoder()
        decoder = user_decoder() if decoder_kind == "user" else build_model(tiny_config, "dlam")[1]
        loss = DLAMLoss(encoder, decoder, variant="dlam")
        assert loss.encoder is encoder
        optimizer = torch.optim.Adam(loss.parameters(), lr=1e-2)
        data = batch(4)
        totals = []
        for _ in range(25):
            total = loss.total(loss(data))
            optimizer.zero_grad()
            total.backward()
            optimizer.step()
            totals.append(total.item())
        assert encoder.module.conv.weight.grad.abs().sum() > 0
        assert totals[-1] < 0.8 * totals[0]

    def test_a_missing_key_names_it(self, tiny_config):
        encoder = TensorDictModule(
            PairConvEncoder(),
            in_keys=["pixels"],
            out_keys=[key for p in PAIRS for key in (("z", p), log_var_key(p))],
        )
        loss = DLAMLoss(encoder, build_model(tiny_config, "dlam")[1], variant="dlam")
        with pytest.raises(KeyError, match="latent"):
            loss(batch())

    def test_a_plain_module_is_refused(self):
        with pytest.raises(TypeError, match="TensorDictModuleBase"):
            DLAMLoss(nn.Linear(2, 2), user_decoder())


class TestFunctional:
    def test_params_are_the_networks_parameters(self, tiny_config):
        encoder, decoder = build_model(tiny_config, "dlam")
        loss = DLAMLoss(encoder, decoder, variant="dlam")
        for params, module in ((loss.encoder_params, encoder), (loss.decoder_params, decoder)):
            expected = dict(module.named_parameters())
            got = {_dotted(k): v for k, v in params.items(True, True)}
            assert {n: id(p) for n, p in expected.items()} == {n: id(got[n]) for n in expected}

    def test_soft_update_keeps_an_ema_of_the_encoder(self, tiny_config):
        encoder, decoder = build_model(tiny_config, "dlam")
        loss = DLAMLoss(encoder, decoder, variant="dlam", delay_encoder=True)
        updater = SoftUpdate(loss, eps=0.8)
        target_before = loss.target_encoder_params.detach().clone()
        torch.testing.assert_close(target_before, loss.encoder_params.detach())
        optimizer = torch.optim.SGD(loss.parameters(), lr=0.5)
        data = batch()
        loss.total(loss(data)).backward()
        optimizer.step()
        source = loss.encoder_params.detach().clone()
        assert (source != target_before).any()
        updater.step()
        expected = target_before.apply(lambda t, s: 0.8 * t + 0.2 * s, source)
        torch.testing.assert_close(loss.target_encoder_params.detach(), expected)
        # The EMA network encodes like a copy of the encoder holding the hand-computed EMA.
        ema_encoder = copy.deepcopy(encoder)
        expected.to_module(ema_encoder)
        reference = TripletEncoder(ema_encoder)(data.clone())
        encoded = loss.encode(data.clone(), target=True)
        for pair in PAIRS:
            torch.testing.assert_close(encoded[loc_key(pair)], reference[loc_key(pair)])
        online = loss.encode(data.clone())
        assert not torch.allclose(online[loc_key("ab")], encoded[loc_key("ab")])

    def test_conversion_keeps_the_functional_buffers_in_sync(self, tiny_config):
        tiny_config.decoder_latent_norm = True
        loss = DLAMLoss(*build_model(tiny_config, "dlam"), variant="dlam")
        loss = loss.to(torch.float64).to(torch.float32)  # each conversion replaces buffers
        loss(batch())  # training mode: the running scale moves
        saved = loss.state_dict()["decoder.latent_norm.running_rms"]
        assert saved.item() != 1.0
        assert saved.item() == loss.decoder_params["latent_norm", "running_rms"].item()

    def test_flop_counter_sees_through_the_params(self, tiny_config):
        loss = DLAMLoss(*build_model(tiny_config, "dlam"), variant="dlam", delay_encoder=True)
        SoftUpdate(loss, eps=0.9)  # the target parameters have their updater
        counter = FlopCounterMode(display=False)
        with counter:
            loss.total(loss(batch())).backward()
        assert counter.get_total_flops() > 0
        # Comparisons other than with itself stay element-wise.
        other = loss.encoder_params.detach().clone()
        assert (loss.encoder_params == other).all()
        assert loss.encoder_params == loss.encoder_params

    def test_checkpoint_names_are_those_of_before(self, tiny_config, tmp_path):
        encoder, decoder = build_model(tiny_config, "dlam")
        loss = DLAMLoss(encoder, decoder, variant="dlam")
        save_model(loss, str(tmp_path / "weights.safetensors"))
        from safetensors import safe_open

        with safe_open(str(tmp_path / "weights.safetensors"), framework="pt") as f:
            names = set(f.keys())
        expected = {f"encoder.{n}" for n in encoder.state_dict()}
        expected |= {f"decoder.{n}" for n in decoder.state_dict()}
        assert names == expected | {"composition.rho_raw"}
        torch.manual_seed(1)
        other = DLAMLoss(*build_model(tiny_config, "dlam"), variant="dlam")
        load_model(other, str(tmp_path / "weights.safetensors"), strict=True)
        torch.testing.assert_close(other.encoder_params.detach(), loss.encoder_params.detach())


def _dotted(key: str | tuple[str, ...]) -> str:
    return key if isinstance(key, str) else ".".join(key)


class TestKeys:
    def test_set_keys_reads_the_renamed_pixels(self, tiny_config):
        encoder, decoder = build_model(tiny_config, "dlam")
        randomise_decoder_output(decoder)  # else loss_rec is the same whatever is decoded
        loss = DLAMLoss(encoder, decoder, variant="dlam").eval()
        data = batch()
        reference = loss(data)
        loss.set_keys(pixels="obs")
        out = loss(TensorDict({"obs": data["pixels"]}, [3]))
        torch.testing.assert_close(out["loss_rec"], reference["loss_rec"])
        torch.testing.assert_close(out["loss_comp"], reference["loss_comp"])
        with pytest.raises(KeyError, match="obs"):
            loss(data)

    def test_set_keys_renames_the_posterior_and_reconstruction_keys(self, tiny_config):
        encoder, decoder = build_model(tiny_config, "dlam")
        randomise_decoder_output(decoder)  # else loss_rec is the same whatever is decoded
        loss = DLAMLoss(encoder, decoder, variant="dlam").eval()
        data = batch()
        reference = loss(data)
        loss.set_keys(loc_ba=("z", "ba"), recon_ac=("rec", "ac"))
        written = loss.model(data.clone())
        assert ("z", "ba") in written.keys(True) and loc_key("ba") not in written.keys(True)
        assert ("rec", "ac") in written.keys(True) and recon_key("ac") not in written.keys(True)
        out = loss(data)
        for key in ("loss_rec", "loss_rev", "loss_comp", "loss_prior"):
            torch.testing.assert_close(out[key], reference[key])
        with pytest.raises(ValueError, match="not an accepted tensordict key"):
            loss.set_keys(latent="x")

    def test_keyword_call_returns_the_out_keys(self, tiny_config):
        encoder, decoder = build_model(tiny_config, "dlam")
        randomise_decoder_output(decoder)  # else loss_rec is the same whatever is decoded
        loss = DLAMLoss(encoder, decoder, variant="dlam").eval()
        data = batch()
        values = loss(pixels=data["pixels"])
        reference = loss(data)
        assert set(loss.out_keys) == set(reference.keys())
        assert len(values) == len(loss.out_keys)
        for key, value in zip(loss.out_keys, values, strict=True):
            torch.testing.assert_close(value, reference[key])


class TestReduction:
    def test_sum_none_and_mean_agree_with_per_example_losses(self, tiny_config):
        encoder, decoder = build_model(tiny_config, "dlam")
        torch.nn.init.normal_(decoder.to_pixels.weight, std=0.1)
        losses = {
            r: DLAMLoss(encoder, decoder, variant="dlam", reduction=r).eval()
            for r in ("mean", "sum", "none")
        }
        data = batch(3)
        out = {r: loss(data) for r, loss in losses.items()}
        # Each example alone, through the default (mean) loss: the per-example values.
        alone = [losses["mean"](data[i : i + 1]) for i in range(3)]
        for key in ("loss_rec", "loss_prior", "loss_comp", "loss_rev"):
            per_example = torch.stack([a[key] for a in alone])
            assert out["none"][key].shape == (3,)
            torch.testing.assert_close(out["none"][key], per_example, rtol=1e-4, atol=1e-7)
            torch.testing.assert_close(out["sum"][key], 3 * out["mean"][key], rtol=1e-5, atol=0)
            torch.testing.assert_close(out["mean"][key], per_example.mean(), rtol=1e-4, atol=0)

    def test_vq_loss_reduction(self, tiny_config):
        tiny_config.quantize = True
        encoder, decoder = build_model(tiny_config, "lam")
        data = batch(3)
        out = {
            r: DLAMLoss(encoder, decoder, variant="lam", reduction=r).eval()(data)
            for r in ("mean", "sum", "none")
        }
        encoded = TripletEncoder(encoder, pairs=FORWARD_PAIRS)(data.clone())
        per_example = torch.stack([encoded["latent", p, "vq_loss"] for p in FORWARD_PAIRS]).mean(0)
        torch.testing.assert_close(out["none"]["loss_vq"], per_example)
        torch.testing.assert_close(out["sum"]["loss_vq"], 3 * out["mean"]["loss_vq"])
        assert out["none"]["perplexity"].item() == out["mean"]["perplexity"].item()

    def test_nested_batch_gives_the_flat_per_example_values(self, tiny_config):
        loss = DLAMLoss(*build_model(tiny_config, "dlam"), variant="dlam", reduction="none")
        loss.eval()
        flat = batch(6)
        nested = loss(flat.reshape(2, 3))
        flat = loss(flat)
        for key in ("loss_rec", "loss_prior", "loss_comp", "loss_rev"):
            assert nested[key].shape == (2, 3)
            torch.testing.assert_close(nested[key].reshape(6), flat[key])

    def test_unknown_reduction_and_batch_level_none_are_refused(self, tiny_config):
        encoder, decoder = build_model(tiny_config, "dlam")
        with pytest.raises(ValueError, match="expected one of"):
            DLAMLoss(encoder, decoder, reduction="max")
        with pytest.raises(ValueError, match="reduction='none'"):
            DLAMLoss(encoder, decoder, reduction="none", scale_invariant_relations=True)
