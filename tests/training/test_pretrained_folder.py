"""Pretrained folders: save_pretrained → from_pretrained gives back the same encoder and policy
(outputs on a fixed input), the folder holds no pickle, and wrong folders are refused."""

from __future__ import annotations

import json
import pickle

import pytest
import torch
from policy.policy_helpers import ACTION_DIM, STATE_DIM, VIEWS, actor_config
from tensordict import NonTensorStack, TensorDict
from tiny_model import TINY_MODEL_SIZES

from dlam.keys import INSTRUCTION_KEY, STATE_KEY, image_key
from dlam.modules import FlowMatchingActor, ModelConfig
from dlam.modules.normalization import compute_feature_stats
from dlam.training import (
    CheckpointManager,
    LoadedPolicy,
    Pretrained,
    PretrainedFolderError,
    checkpoint_description,
    from_pretrained,
    load_policy,
    load_pretrained,
    make_loss,
    policy_description,
    read_pretrained_config,
    save_pretrained,
)

RES = TINY_MODEL_SIZES["image_size"]
#: A loss option and a model-size departure off their defaults, recorded in the card.
LOSS_OPTIONS = {"free_nats": 0.25, "rho_max": 0.5}
RUN_CONFIG = {
    "data": {"path": "data/mw-tiny"},
    "trainer": {"steps": 40},
    "optim": {"lr": 1e-3, "rho_lr_scale": 10.0},
    "preset": {"name": "metaworld_wrist", "departures": ["model_size.decoder_latent_norm=true"]},
}


def pretrained_checkpoint(root) -> Pretrained:
    """A tiny dlam model with a random ρ, saved at step 12 as a training checkpoint, loaded."""
    config = ModelConfig(**TINY_MODEL_SIZES, decoder_latent_norm=True)
    loss = make_loss(config, "dlam", **LOSS_OPTIONS)
    with torch.no_grad():
        loss.composition.rho_raw.fill_(0.3)
    CheckpointManager(root / "checkpoints").save(
        12,
        model=loss,
        trainer_state={},
        config=checkpoint_description(
            variant="dlam", model_config=config, loss_options=LOSS_OPTIONS, config=RUN_CONFIG
        ),
        variant="dlam",
    )
    return load_pretrained(root)


def policy_checkpoint(root) -> LoadedPolicy:
    """A tiny two-view latent policy with fitted (random) normalisation, saved at step 7."""
    actor = FlowMatchingActor(actor_config(normalization="mean_std"))
    g = torch.Generator().manual_seed(5)
    stats = {
        name: compute_feature_stats(torch.randn(50, *shape, generator=g) * 3 + 2)
        for name, shape in actor.normalizer.shapes.items()
    }
    actor.normalizer.set_stats(stats)
    encoder = {"path": "runs/pretrain/dlam-seed0", "variant": "dlam", "step": 12}
    description = policy_description(
        actor.config,
        encoder=encoder,
        replan_every=2,
        config={"data_path": "data/mw-tiny", "policy": {"name": "flow"}, "trainer": {"steps": 7}},
        normalization={  # what fit_normalizer records
            "mode": "mean_std",
            "std_floor": {"absolute": 1e-8, "relative": 1e-2},
            "features": {
                name: {"shape": list(shape), "count": 50, "source": "split 'train' of mw-tiny"}
                for name, shape in actor.normalizer.shapes.items()
            },
        },
        render={"simulator": "metaworld", "cameras": {}, "settings": {"shadows": False}},
    )
    CheckpointManager(root / "checkpoints").save(
        7, model=actor, trainer_state={}, config=description, variant="policy/flow/dlam"
    )
    return load_policy(root)


def frames(seed: int) -> torch.Tensor:
    return torch.rand(2, 3, RES, RES, generator=torch.Generator().manual_seed(seed))


def policy_batch() -> TensorDict:
    g = torch.Generator().manual_seed(9)
    batch = TensorDict(
        {
            **{
                image_key(v): torch.randint(0, 256, (2, 3, RES, RES), generator=g).to(torch.uint8)
                for v in VIEWS
            },
            STATE_KEY: torch.randn(2, STATE_DIM, generator=g),
        },
        batch_size=[2],
    )
    texts = list(actor_config().instructions)
    batch.set(INSTRUCTION_KEY, NonTensorStack(*texts[:2], batch_size=[2]))
    return batch


def assert_no_pickle(folder) -> None:
    """Only JSON, safetensors and markdown; no file opens like a pickle or a torch zip."""
    names = sorted(p.name for p in folder.iterdir())
    assert names == ["README.md", "config.json", "model.safetensors"]
    for path in folder.iterdir():
        head = path.read_bytes()[:2]
        assert head[:1] != pickle.PROTO and head != b"PK", path


def save_and_reload(model, folder, monkeypatch):
    """``model.save_pretrained(folder)``, checked pickle-free, then loaded by its class with
    ``torch.load`` (the pickle reader) made to fail."""
    assert model.save_pretrained(folder) == folder
    assert_no_pickle(folder)
    monkeypatch.setattr(torch, "load", lambda *a, **k: pytest.fail("torch.load was called"))
    return type(model).from_pretrained(folder)


class TestEncoderFolder:
    def test_round_trip_gives_the_same_means(self, tmp_path, monkeypatch):
        pre, folder = pretrained_checkpoint(tmp_path / "run"), tmp_path / "folder"
        back = save_and_reload(pre, folder, monkeypatch)
        assert isinstance(back, Pretrained)
        assert (back.variant, back.step, back.path) == ("dlam", 12, folder)
        assert back.model_config == pre.model_config and back.loss_options == LOSS_OPTIONS
        assert back.config == RUN_CONFIG
        assert back.rho == pytest.approx(0.5 * torch.tanh(torch.tensor(0.3)).item())
        source, target = frames(1), frames(2)
        with torch.no_grad():
            loc, log_var = pre.encoder(source, target)
            loc2, log_var2 = back.encoder(source, target)
            recon, recon2 = pre.decoder(source, loc), back.decoder(source, loc2)
        assert torch.equal(loc2, loc) and torch.equal(log_var2, log_var)
        assert torch.equal(recon2, recon)
        assert not back.encoder.training

    def test_config_and_model_card(self, tmp_path):
        pre = pretrained_checkpoint(tmp_path / "run")
        folder = save_pretrained(pre, tmp_path / "folder")
        config = json.loads((folder / "config.json").read_text())
        assert (config["format"], config["kind"], config["variant"]) == (
            "dlam-pretrained",
            "encoder",
            "dlam",
        )
        assert config["model_config"]["decoder_latent_norm"] is True
        assert config["source"] == str(pre.path)
        card = (folder / "README.md").read_text()
        assert card.startswith("---\nlibrary_name: dlam\n")
        assert "- variant: `dlam`" in card and "- steps: 12 (of 40 planned)" in card
        assert "- data: `data/mw-tiny`" in card
        assert (
            "departures from the paper: `model_size.decoder_latent_norm=True`, "
            "`optim.rho_lr_scale=10.0`"
        ) in card
        assert "`model.free_nats=0.25`" in card and "Pretrained.from_pretrained" in card
        assert (
            "- preset: `metaworld_wrist` (departures it lists: "
            "`model_size.decoder_latent_norm=true`)"
        ) in card

    def test_the_evaluation_reads_the_preset_of_the_run(self, tmp_path):
        from dlam.eval import EvalModel

        info = EvalModel.from_pretrained(pretrained_checkpoint(tmp_path / "run")).describe()
        assert info["preset"] == RUN_CONFIG["preset"]


class TestPolicyFolder:
    def test_round_trip_generates_the_same_chunk(self, tmp_path, monkeypatch):
        policy, folder = policy_checkpoint(tmp_path / "run"), tmp_path / "folder"
        back = save_and_reload(policy, folder, monkeypatch)
        assert isinstance(back, LoadedPolicy)
        assert (back.step, back.replan_every, back.path) == (7, 2, folder)
        assert back.config == policy.config and back.encoder == policy.encoder
        assert back.render == policy.render and back.normalization == policy.normalization
        for name in policy.actor.normalizer.shapes:
            key = name.replace("/", "__")
            a, b = policy.actor.normalizer.features[key], back.actor.normalizer.features[key]
            assert torch.equal(a.mean, b.mean) and torch.equal(a.scale, b.scale)
        batch = policy_batch()
        with torch.no_grad():
            action, latents = policy.actor.generate(
                batch, generator=torch.Generator().manual_seed(3)
            )
            action2, latents2 = back.actor.generate(
                batch, generator=torch.Generator().manual_seed(3)
            )
        assert torch.equal(action2, action)
        assert latents2.keys() == latents.keys() == set(VIEWS)
        assert all(torch.equal(latents2[v], latents[v]) for v in VIEWS)
        # the statistics matter: the unnormalised latents (mean 2, std 3) are off the N(0, 1) scale
        assert all(latents[v].abs().mean() > 1.0 for v in VIEWS)

    def test_config_records_normalisation_and_card(self, tmp_path):
        folder = policy_checkpoint(tmp_path / "run").save_pretrained(tmp_path / "folder")
        config = read_pretrained_config(folder, kind="policy")
        assert config["normalization"]["mode"] == "mean_std"
        assert "normalizer.features.action.mean" in config["normalization"]["tensors"]
        assert config["encoder"]["variant"] == "dlam"
        card = (folder / "README.md").read_text()
        assert "- variant: `policy/flow/dlam`" in card and "- steps: 7" in card
        assert "`action` from split 'train' of mw-tiny" in card
        assert "LoadedPolicy.from_pretrained" in card and "`mean_std`" in card

    def test_action_only_policy_without_normalisation(self, tmp_path, monkeypatch):
        config = actor_config(latent_views=(), num_latents=0, latent_dim=0)
        policy = LoadedPolicy(
            actor=FlowMatchingActor(config).eval(),
            config=config,
            encoder=None,
            replan_every=3,
            step=0,
            path=None,
        )
        back = save_and_reload(policy, tmp_path / "folder", monkeypatch)
        assert back.encoder is None and back.normalization == {
            "mode": "none",
            "features": {"action": [ACTION_DIM], "state": [STATE_DIM]},
        }
        batch = policy_batch()
        with torch.no_grad():
            chunks = [
                p.actor.generate(batch, generator=torch.Generator().manual_seed(4))
                for p in (policy, back)
            ]
        assert torch.equal(chunks[0][0], chunks[1][0]) and chunks[1][1] == {}
        card = (tmp_path / "folder" / "README.md").read_text()
        assert "action-only" in card and "- variant: `policy`" in card and "- data: not" in card


class TestLoadersTakeFolders:
    def test_load_pretrained_and_load_policy_read_folders(self, tmp_path):
        encoder = pretrained_checkpoint(tmp_path / "run").save_pretrained(tmp_path / "enc")
        policy = policy_checkpoint(tmp_path / "prun").save_pretrained(tmp_path / "pol")
        pre = load_pretrained(encoder)
        assert isinstance(pre, Pretrained) and (pre.path, pre.step) == (encoder, 12)
        loaded = load_policy(policy)
        assert isinstance(loaded, LoadedPolicy) and (loaded.path, loaded.step) == (policy, 7)
        with pytest.raises(PretrainedFolderError, match="holds a dlam policy"):
            load_pretrained(policy)
        with pytest.raises(PretrainedFolderError, match="holds a dlam encoder"):
            load_policy(encoder)


class TestRefusals:
    def test_wrong_kind(self, tmp_path):
        folder = pretrained_checkpoint(tmp_path / "run").save_pretrained(tmp_path / "enc")
        with pytest.raises(PretrainedFolderError, match="holds a dlam encoder.*not a policy"):
            LoadedPolicy.from_pretrained(folder)
        assert isinstance(from_pretrained(folder), Pretrained)

    def test_checkpoint_and_foreign_folders(self, tmp_path):
        pre = pretrained_checkpoint(tmp_path / "run")
        with pytest.raises(PretrainedFolderError, match="training checkpoint: load it with"):
            from_pretrained(pre.path)
        (tmp_path / "lerobot").mkdir()
        (tmp_path / "lerobot" / "config.json").write_text(json.dumps({"type": "act"}))
        with pytest.raises(PretrainedFolderError, match="not a dlam pretrained folder"):
            from_pretrained(tmp_path / "lerobot")
        with pytest.raises(PretrainedFolderError, match="config.json is missing"):
            from_pretrained(tmp_path / "nothing")

    def test_corrupt_weights_and_overwrite(self, tmp_path):
        pre = pretrained_checkpoint(tmp_path / "run")
        folder = pre.save_pretrained(tmp_path / "folder")
        with pytest.raises(FileExistsError, match="overwrite"):
            pre.save_pretrained(folder)
        with pytest.raises(FileExistsError, match="other files"):
            pre.save_pretrained(pre.path, overwrite=True)
        assert pre.save_pretrained(folder, overwrite=True) == folder
        weights = folder / "model.safetensors"
        weights.write_bytes(weights.read_bytes()[:-8] + b"\0" * 8)
        with pytest.raises(PretrainedFolderError, match="SHA-256"):
            from_pretrained(folder)
        with pytest.raises(TypeError, match="Pretrained or a LoadedPolicy"):
            save_pretrained(pre.loss, tmp_path / "x")
