import pytest
import torch
from tensordict import TensorDict
from tiny_model import randomise_decoder_output

from dlam.keys import loc_key, log_var_key
from dlam.modules import build_model
from dlam.modules.triplet import TripletEncoder
from dlam.objectives import DLAMLoss, check_finite_losses
from dlam.variants import VARIANTS

EXPECTED_TERMS = {
    "lam": {"loss_rec"},
    "alam": {"loss_rec", "loss_comp", "loss_rev"},
    "dlam_no_relations": {"loss_rec", "loss_prior"},
    "dlam_mean_only": {"loss_rec", "loss_prior", "loss_comp", "loss_rev"},
    "dlam_rho0": {"loss_rec", "loss_prior", "loss_comp", "loss_rev"},
    "dlam": {"loss_rec", "loss_prior", "loss_comp", "loss_rev"},
}


def batch(b=2, size=16):
    return TensorDict(
        {"pixels": torch.randint(0, 256, (b, 3, 3, size, size), dtype=torch.uint8)}, [b]
    )


@pytest.mark.parametrize("variant", sorted(VARIANTS))
def test_variant_terms_and_total(variant, tiny_config):
    loss = DLAMLoss(*build_model(tiny_config, variant), variant=variant)
    out = loss(batch())
    terms = {k for k in out.keys() if k.startswith("loss_")}
    assert terms == EXPECTED_TERMS[variant]
    total = loss.total(out)
    assert total.item() == pytest.approx(sum(out[t].item() for t in terms), rel=1e-6)


@pytest.mark.parametrize("variant", ["lam", "dlam_no_relations"])
def test_relation_weights_are_inert_without_relation_terms(variant, tiny_config):
    x, totals = batch(), []
    for coef in (0.05, 0.01):
        torch.manual_seed(0)
        loss = DLAMLoss(
            *build_model(tiny_config, variant), variant=variant, comp_coef=coef, rev_coef=coef
        )
        totals.append(loss.total(loss(x)))
    assert torch.equal(totals[0], totals[1])


def test_weighted_entries_match_component_coefficients(tiny_config):
    enc, dec = build_model(tiny_config, "dlam")
    loss = DLAMLoss(enc, dec, prior_coef=0.005, comp_coef=0.05, rev_coef=0.05, free_nats=0.0)
    out = loss(batch())
    assert out["loss_comp"].item() == pytest.approx(0.05 * out["comp_discrepancy"].item(), rel=1e-5)
    assert out["loss_rev"].item() == pytest.approx(0.05 * out["rev_discrepancy"].item(), rel=1e-5)
    assert out["loss_prior"].item() == pytest.approx(0.005 * out["kl"].item(), rel=1e-5)


def test_gradients_reach_encoder_decoder_and_rho(tiny_config):
    enc, dec = build_model(tiny_config, "dlam")
    randomise_decoder_output(dec)  # the zero-initialised output passes no gradient back
    loss = DLAMLoss(enc, dec, variant="dlam")
    out = loss(batch())
    # the reconstruction term alone reaches the encoder, through the decoder's reading of the mean
    rec_grads = torch.autograd.grad(
        out["loss_rec"], list(enc.parameters()), retain_graph=True, allow_unused=True
    )
    assert sum(float(g.abs().sum()) for g in rec_grads if g is not None) > 0
    loss.total(out).backward()
    assert all(p.grad is not None for p in enc.parameters())
    assert all(p.grad is not None for p in dec.parameters())
    assert loss.composition.rho_raw.grad is not None


def test_mean_only_has_zero_log_variance_and_half_norm_prior(tiny_config):
    enc, dec = build_model(tiny_config, "dlam_mean_only")
    td = TripletEncoder(enc)(batch())
    for pair in ("ab", "bc", "ac", "ba"):
        assert torch.equal(td[log_var_key(pair)], torch.zeros_like(td[log_var_key(pair)]))
    loss = DLAMLoss(enc, dec, variant="dlam_mean_only", free_nats=0.0, prior_coef=1.0)
    out = loss(batch())
    assert out["rho"].item() == 0.0
    assert out["sigma_mean"].item() == pytest.approx(1.0)


def test_rho0_and_no_relations_have_no_learned_rho(tiny_config):
    for variant in ("dlam_rho0", "dlam_no_relations", "alam"):
        loss = DLAMLoss(*build_model(tiny_config, variant), variant=variant)
        assert loss.rho.item() == 0.0
        assert all("rho_raw" not in name for name, _ in loss.named_parameters())


def test_alam_uses_additive_composition(tiny_config):
    loss = DLAMLoss(*build_model(tiny_config, "alam"), variant="alam")
    assert loss.composition.operator == "additive"
    td = loss.model(batch())
    z_ab, z_bc, z_ac = (td[loc_key(p)] for p in ("ab", "bc", "ac"))
    expected = (z_ac - (z_ab + z_bc)).pow(2).mean()
    assert loss(td)["comp_discrepancy"].item() == pytest.approx(expected.item(), rel=1e-4)


def test_variant_and_head_must_agree(tiny_config):
    enc, dec = build_model(tiny_config, "alam")
    with pytest.raises(ValueError, match="needs a 'gaussian' head"):
        DLAMLoss(enc, dec, variant="dlam")
    with pytest.raises(ValueError, match="unknown variant"):
        DLAMLoss(enc, dec, variant="vae")


def test_vq_lam_adds_vq_terms(tiny_config):
    tiny_config.quantize = True
    loss = DLAMLoss(*build_model(tiny_config, "lam"), variant="lam")
    out = loss(batch())
    assert {"loss_rec", "loss_vq"} == {k for k in out.keys() if k.startswith("loss_")}
    assert 1.0 <= out["perplexity"].item() <= tiny_config.num_codes


def test_under_bf16_autocast(tiny_config):
    loss = DLAMLoss(*build_model(tiny_config, "dlam"), variant="dlam")
    with torch.autocast("cpu", dtype=torch.bfloat16):
        out = loss(batch())
    assert out["loss_comp"].dtype == torch.float32
    loss.total(out).backward()
    assert torch.isfinite(loss.total(out).detach())


def test_set_keys_reroutes_pixels(tiny_config):
    loss = DLAMLoss(*build_model(tiny_config, "dlam"), variant="dlam")
    loss.set_keys(pixels="frames")
    td = TensorDict({"frames": batch()["pixels"]}, [2])
    assert "loss_rec" in loss(td).keys()


def test_exploding_log_variance_is_reported_with_step():
    losses = TensorDict({"loss_rec": torch.tensor(0.1), "loss_comp": torch.tensor(float("inf"))})
    with pytest.raises(FloatingPointError, match="step 12.*loss_comp"):
        check_finite_losses(losses, step=12)
    check_finite_losses(TensorDict({"loss_rec": torch.tensor(0.1)}), step=1)


def test_relation_warmup_ramps_the_relation_weights(tiny_config):
    loss = DLAMLoss(*build_model(tiny_config, "dlam"), variant="dlam", relation_warmup_steps=4)
    data = batch()
    scales = []
    for _ in range(6):
        out = loss(data)
        scales.append(out["relation_scale"].item())
        ratio = out["loss_comp"].item() / (0.05 * out["comp_discrepancy"].item())
        assert ratio == pytest.approx(scales[-1], rel=1e-4)
    assert scales == [0.25, 0.5, 0.75, 1.0, 1.0, 1.0]
    loss.eval()
    loss(data)
    assert loss.train_calls.item() == 6  # evaluation calls do not advance the ramp


def test_prior_warmup_ramps_the_prior_weight(tiny_config):
    """KL annealing: loss_prior is the un-ramped one times min(1, step / N); the rest is equal."""
    encoder, decoder = build_model(tiny_config, "dlam_no_relations")
    ramped = DLAMLoss(encoder, decoder, variant="dlam_no_relations", prior_warmup_steps=4)
    plain = DLAMLoss(encoder, decoder, variant="dlam_no_relations")
    data = batch()
    for step in range(1, 7):
        out, ref = ramped(data), plain(data)
        expected = min(1.0, step / 4)
        assert out["prior_scale"].item() == pytest.approx(expected)
        prior = expected * ref["loss_prior"].item()
        assert out["loss_prior"].item() == pytest.approx(prior, rel=1e-5)
        assert out["loss_rec"].item() == pytest.approx(ref["loss_rec"].item(), rel=1e-6)
    assert "prior_scale" not in plain(data).keys()


def test_negative_warmup_is_refused(tiny_config):
    with pytest.raises(ValueError, match="prior_warmup_steps must be >= 0"):
        DLAMLoss(*build_model(tiny_config, "dlam"), variant="dlam", prior_warmup_steps=-1)


def test_decoder_source_masking_only_in_training(tiny_config):
    tiny_config.decoder_source_mask_ratio = 0.5
    _, decoder = build_model(tiny_config, "dlam")
    torch.nn.init.normal_(decoder.to_pixels.weight)  # the zero-initialised output hides inputs
    source, loc = torch.rand(4, 3, 16, 16), torch.randn(4, 2, 4)
    decoder.eval()
    torch.testing.assert_close(decoder(source, loc), decoder(source, loc))
    decoder.train()
    torch.manual_seed(1)
    a = decoder(source, loc)
    torch.manual_seed(2)
    assert not torch.allclose(a, decoder(source, loc))
