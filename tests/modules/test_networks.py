import pytest
import torch
from tensordict import TensorDict
from tensordict.nn import TensorDictModule, TensorDictSequential
from tiny_model import randomise_decoder_output

from dlam.keys import loc_key, log_var_key, recon_key
from dlam.modules import (
    MODEL_PRESETS,
    Attention,
    GaussianHead,
    LatentScaleNorm,
    PatchTokenizer,
    TripletDecoder,
    TripletEncoder,
    VectorQuantizer,
    build_model,
    unpatchify,
)


class TestGaussianHead:
    def test_clips_log_variance(self):
        head = GaussianHead(log_var_min=-10, log_var_max=2)
        loc, log_var = head(torch.zeros(3), torch.tensor([-50.0, 0.5, 9.0]))
        assert log_var.tolist() == [-10.0, 0.5, 2.0]
        assert loc.dtype == torch.float32

    @pytest.mark.parametrize("mode", ["fixed_sigma", "deterministic"])
    def test_unit_sigma_modes(self, mode):
        _, log_var = GaussianHead(mode=mode)(torch.randn(2, 3), torch.randn(2, 3))
        assert torch.equal(log_var, torch.zeros(2, 3))

    def test_bad_mode(self):
        with pytest.raises(ValueError, match="mode"):
            GaussianHead(mode="beta")


class TestAttention:
    def test_math_and_sdpa_agree(self):
        attn = Attention(32, 4, impl="math")
        sdpa = Attention(32, 4, impl="sdpa")
        sdpa.load_state_dict(attn.state_dict())
        x = torch.randn(2, 7, 32)
        mask = torch.ones(7, 7, dtype=torch.bool).tril()
        torch.testing.assert_close(attn(x), sdpa(x))
        torch.testing.assert_close(attn(x, mask), sdpa(x, mask))


class TestTokenizer:
    def test_patchify_linear_round_trip(self):
        tok = PatchTokenizer(16, 4, 48)
        # a patchify + linear map with identity weights is a pure re-layout: unpatchify inverts it
        with torch.no_grad():
            tok.stem.weight.copy_(torch.eye(48).view(48, 3, 4, 4))
            tok.stem.bias.zero_()
            tok.pos_embed.zero_()
        frames = torch.rand(2, 3, 16, 16)
        tokens = tok(frames)
        assert tokens.shape == (2, 16, 48)
        torch.testing.assert_close(unpatchify(tokens, 4, tok.grid), frames * 2 - 1)

    def test_bad_patch(self):
        with pytest.raises(ValueError, match="does not divide"):
            PatchTokenizer(16, 5, 8)


class TestModel:
    def test_shapes_and_keys(self, tiny_config):
        encoder, decoder = build_model(tiny_config, "dlam")
        td = TensorDict({"pixels": torch.rand(3, 3, 3, 16, 16)}, [3])
        TensorDictSequential(TripletEncoder(encoder), TripletDecoder(decoder))(td)
        for pair in ("ab", "bc", "ac", "ba"):
            assert td[loc_key(pair)].shape == (3, 2, 4)
            assert td[log_var_key(pair)].shape == (3, 2, 4)
        for pair in ("ab", "bc", "ac"):
            assert td[recon_key(pair)].shape == (3, 3, 16, 16)

    def test_encode_pairs_matches_single_pair_calls(self, tiny_config):
        encoder, _ = build_model(tiny_config, "dlam")
        frames = torch.rand(2, 3, 3, 16, 16)
        out = encoder.encode_pairs(frames, [(0, 1), (1, 0), (0, 2)])
        for i, (s, t) in enumerate([(0, 1), (1, 0), (0, 2)]):
            loc, log_var = encoder(frames[:, s], frames[:, t])
            torch.testing.assert_close(out.loc[i], loc)
            torch.testing.assert_close(out.log_var[i], log_var)

    def test_encoder_as_tensordict_module(self, tiny_config):
        encoder, _ = build_model(tiny_config, "dlam")
        module = TensorDictModule(
            encoder, in_keys=["source", "target"], out_keys=["loc", "log_var"]
        )
        td = module(
            TensorDict(
                {"source": torch.rand(2, 3, 16, 16), "target": torch.rand(2, 3, 16, 16)}, [2]
            )
        )
        assert td["loc"].shape == (2, 2, 4)

    def test_decoder_sees_only_source_and_mean(self, tiny_config):
        encoder, decoder = build_model(tiny_config, "dlam")
        randomise_decoder_output(decoder)  # the zero-initialised output hides what it reads
        module = TripletDecoder(decoder)
        td = TripletEncoder(encoder)(TensorDict({"pixels": torch.rand(2, 3, 3, 16, 16)}, [2]))
        before = module(td.clone())[recon_key("ab")]
        # neither the log-variance nor the target frame (b) may matter
        other = td.clone()
        other[log_var_key("ab")] = other[log_var_key("ab")] + 5.0
        other["pixels"][:, 1] = torch.rand(2, 3, 16, 16)
        torch.testing.assert_close(module(other)[recon_key("ab")], before)
        # the source frame (a) and the mean do
        other = td.clone()
        other["pixels"][:, 0] = torch.rand(2, 3, 16, 16)
        assert (module(other)[recon_key("ab")] - before).abs().amax() > 1e-3
        other = td.clone()
        other[loc_key("ab")] = other[loc_key("ab")] + torch.randn(2, 2, 4)
        assert (module(other)[recon_key("ab")] - before).abs().amax() > 1e-3

    def test_paper_preset_sizes(self):
        cfg = MODEL_PRESETS["paper"]
        assert (cfg.image_size, cfg.num_latents, cfg.latent_dim, cfg.width) == (224, 7, 128, 768)

    def test_quantizer_only_for_lam(self, tiny_config):
        tiny_config.quantize = True
        with pytest.raises(ValueError, match="lam"):
            build_model(tiny_config, "dlam")
        encoder, _ = build_model(tiny_config, "lam")
        assert isinstance(encoder.quantizer, VectorQuantizer)


class TestVectorQuantizer:
    def test_nearest_code_and_straight_through(self):
        vq = VectorQuantizer(3, 2)
        with torch.no_grad():
            vq.codebook.weight.copy_(torch.tensor([[0.0, 0.0], [1.0, 1.0], [-1.0, 2.0]]))
        z = torch.tensor([[[0.9, 1.2], [-0.8, 1.9]]], requires_grad=True)
        z_q, codes, loss = vq(z)
        assert codes.tolist() == [[1, 2]]
        torch.testing.assert_close(z_q.detach(), torch.tensor([[[1.0, 1.0], [-1.0, 2.0]]]))
        z_q.sum().backward()
        torch.testing.assert_close(z.grad, torch.ones_like(z))
        # codebook + 0.25 commitment, both the mean squared distance
        sq = ((torch.tensor([[1.0, 1.0], [-1.0, 2.0]]) - z.detach()) ** 2).mean()
        assert loss.item() == pytest.approx(1.25 * sq.item())

    def test_perplexity(self):
        assert VectorQuantizer.perplexity(torch.tensor([0, 1, 2, 3]), 4).item() == pytest.approx(4)
        assert VectorQuantizer.perplexity(torch.tensor([2, 2, 2]), 4).item() == pytest.approx(1)


class TestBadInput:
    @pytest.fixture
    def encoder_module(self, tiny_config):
        return TripletEncoder(build_model(tiny_config, "dlam")[0])

    def test_wrong_frame_count(self, encoder_module):
        with pytest.raises(ValueError, match="holds 2 frames"):
            encoder_module(TensorDict({"pixels": torch.rand(2, 2, 3, 16, 16)}, [2]))

    def test_channels_last(self, encoder_module):
        with pytest.raises(ValueError, match="channels-last"):
            encoder_module(TensorDict({"pixels": torch.rand(2, 3, 16, 16, 3)}, [2]))

    def test_nan_frames(self, encoder_module):
        pixels = torch.rand(2, 3, 3, 16, 16)
        pixels[0, 1, 0, 0, 0] = float("nan")
        with pytest.raises(ValueError, match="NaN"):
            encoder_module(TensorDict({"pixels": pixels}, [2]))

    def test_float_out_of_range(self, encoder_module):
        with pytest.raises(ValueError, match=r"\[0, 1\]"):
            encoder_module(TensorDict({"pixels": torch.rand(2, 3, 3, 16, 16) * 255}, [2]))

    def test_wrong_resolution(self, encoder_module):
        with pytest.raises(ValueError, match="expects"):
            encoder_module(TensorDict({"pixels": torch.rand(2, 3, 3, 32, 32)}, [2]))

    def test_decoder_rejects_mismatched_latents(self, tiny_config):
        _, decoder = build_model(tiny_config, "dlam")
        with pytest.raises(ValueError, match="expects"):
            decoder(torch.rand(2, 3, 16, 16), torch.rand(2, 3, 4))


def test_decoder_latent_broadcast_reaches_every_source_token(tiny_config):
    tiny_config.decoder_latent_broadcast = True
    _, decoder = build_model(tiny_config, "dlam")
    source = torch.rand(2, 3, 16, 16)
    loc = torch.zeros(2, 2, 4, requires_grad=True)
    tokens = []
    decoder.transformer.register_forward_pre_hook(lambda _, args: tokens.append(args[0]))
    decoder(source, loc)
    # every source token (after the K latent tokens) depends on the means
    grads = torch.autograd.grad(tokens[0][:, 2:].sum(), loc)[0]
    assert grads.abs().sum() > 0
    tiny_config.decoder_latent_broadcast = False
    _, plain = build_model(tiny_config, "dlam")
    assert plain.broadcast_proj is None


class TestLatentScaleNorm:
    def test_batch_scale_in_training_running_scale_in_evaluation(self):
        norm = LatentScaleNorm(momentum=0.5)
        loc = torch.tensor([[[3.0, -4.0]], [[0.0, 0.0]]], requires_grad=True)  # [B=2, K=1, d=2]
        rms = (25.0 / 4) ** 0.5  # sqrt(mean of 9, 16, 0, 0)
        out = norm(loc)
        torch.testing.assert_close(out, loc.detach() / (rms + 1e-8))
        torch.testing.assert_close(norm.running_rms, torch.tensor(0.5 * 1.0 + 0.5 * rms))
        # the scale is not differentiated: the gradient of sum(out) is 1 / rms everywhere
        (grad,) = torch.autograd.grad(out.sum(), loc)
        torch.testing.assert_close(grad, torch.full_like(loc, 1 / (rms + 1e-8)))
        norm.eval()
        small = 1e-3 * torch.ones(2, 1, 2)
        torch.testing.assert_close(norm(small), small / (norm.running_rms + 1e-8))
        torch.testing.assert_close(norm(torch.zeros(2, 1, 2)), torch.zeros(2, 1, 2))

    def test_decoder_reads_the_means_whatever_their_scale(self, tiny_config):
        tiny_config.decoder_latent_norm = True
        _, decoder = build_model(tiny_config, "dlam")
        torch.nn.init.normal_(decoder.to_pixels.weight)  # a decoder whose output depends on z
        source, loc = torch.rand(2, 3, 16, 16), torch.randn(2, 2, 4)
        decoder.train()
        torch.testing.assert_close(
            decoder(source, loc), decoder(source, 0.01 * loc), rtol=1e-4, atol=1e-5
        )
        with pytest.raises(ValueError, match="momentum"):
            LatentScaleNorm(momentum=0.0)
