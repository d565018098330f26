"""A short CPU training run on synthetic sprite video: the losses do what they are for."""

import pytest
import torch

from dlam.data.synthetic import make_translation_video, sample_sprite_triplets
from dlam.eval import length_aware_compose, symmetric_residual
from dlam.keys import loc_key
from dlam.modules import ModelConfig, build_model
from dlam.objectives import DLAMLoss

CONFIG = dict(
    image_size=32,
    patch_size=8,
    width=64,
    encoder_depth=2,
    decoder_depth=2,
    num_heads=2,
    num_latents=2,
    latent_dim=8,
    fusion="early",
)
STEPS, BATCH, GAP = 150, 32, 2


def train(variant: str, video) -> tuple[list[float], float, float]:
    """Train ``variant``; return the per-step reconstruction MSE, the held-out R_comp at 2k and
    the held-out MSE gain of decoding with the true z over z = 0."""
    torch.manual_seed(0)
    loss = DLAMLoss(*build_model(ModelConfig(**CONFIG), variant), variant=variant)
    optim = torch.optim.AdamW(loss.parameters(), lr=2e-3)
    gen = torch.Generator().manual_seed(0)
    rec = []
    for _ in range(STEPS):
        # fp32: emulated bf16 (CPUs without AMX / AVX512-BF16) made this test ~10x slower
        out = loss(sample_sprite_triplets(video, BATCH, GAP, generator=gen))
        optim.zero_grad()
        loss.total(out).backward()
        optim.step()
        rec.append(out["rec_mse"].item())
    held_out = sample_sprite_triplets(video, 256, GAP, generator=torch.Generator().manual_seed(99))
    with torch.no_grad():
        td = loss.model(held_out)
        source, target = (held_out["pixels"][:, i].float() / 255 for i in (0, 1))
        z = td[loc_key("ab")]
        mse_zero = (loss.decoder(source, torch.zeros_like(z)) - target).pow(2).mean()
        z_gain = (mse_zero - (loss.decoder(source, z) - target).pow(2).mean()).item()
    chain = torch.stack([td[loc_key("ab")], td[loc_key("bc")]], dim=1)
    r_comp = symmetric_residual(td[loc_key("ac")], length_aware_compose(chain)).mean().item()
    return rec, r_comp, z_gain


@pytest.fixture(scope="module")
def video():
    # a panning camera: every pixel moves, so copying the source explains little of the target
    return make_translation_video(64, 24, image_size=32, seed=0)


def test_reconstruction_falls_and_composition_residual_beats_no_relations(video):
    rec_dlam, r_comp_dlam, _ = train("dlam", video)
    rec_none, r_comp_none, z_gain_none = train("dlam_no_relations", video)
    # the latent of the unconstrained model carries information the decoder uses
    assert z_gain_none > 0, z_gain_none
    for rec in (rec_dlam, rec_none):
        first, last = sum(rec[:10]) / 10, sum(rec[-10:]) / 10
        assert last < 0.7 * first, (first, last)
    assert r_comp_dlam < r_comp_none, (r_comp_dlam, r_comp_none)
