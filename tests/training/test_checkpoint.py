"""Checkpoint writing, refusal of bad checkpoints, and the ``load_pretrained`` round trip."""

from __future__ import annotations

import hashlib
import json
import shutil
from pathlib import Path

import pytest
import torch
from safetensors.torch import save_file
from tensordict import TensorDict
from tiny_model import randomise_decoder_output

from dlam.modules import ModelConfig
from dlam.training import (
    CheckpointError,
    CheckpointManager,
    checkpoint_description,
    load_pretrained,
    load_trainer_state,
    load_weights,
    make_loss,
    resolve_checkpoint,
)
from dlam.training.checkpoint import MANIFEST_FILE, STATE_FILE, WEIGHTS_FILE

LOSS_OPTIONS = {"comp_coef": 0.05, "rev_coef": 0.05}


def save_run(root: Path, config: ModelConfig, step: int = 7, variant: str = "dlam"):
    """A trained-looking loss (ρ moved off 0, a decoder whose output depends on its inputs) saved
    as the step-``step`` checkpoint of ``root``."""
    loss = make_loss(config, variant, **LOSS_OPTIONS)
    randomise_decoder_output(loss.decoder, seed=step)
    if variant == "dlam":
        with torch.no_grad():
            loss.composition.rho_raw.fill_(0.37)
    optimizer = torch.optim.AdamW(loss.parameters())
    manager = CheckpointManager(root / "checkpoints")
    path = manager.save(
        step,
        model=loss,
        trainer_state={
            "optimizer": optimizer.state_dict(),
            "rng": {"torch": torch.get_rng_state()},
        },
        config=checkpoint_description(
            variant=variant, model_config=config, loss_options=LOSS_OPTIONS, config={"seed": 3}
        ),
        variant=variant,
    )
    return loss, path


class TestCheckpointManager:
    def test_layout_latest_and_keep(self, tmp_path, tiny_config):
        loss = make_loss(tiny_config, "lam")
        manager = CheckpointManager(tmp_path / "checkpoints", keep=2)
        assert manager.latest() is None
        for step in (2, 4, 6):
            manager.save(step, model=loss, trainer_state={}, config={}, variant="lam")
        assert [p.name for p in manager.checkpoints()] == ["step_00000004", "step_00000006"]
        assert manager.latest().name == "step_00000006"
        assert sorted(p.name for p in (tmp_path / "checkpoints").iterdir()) == [
            "latest",
            "step_00000004",
            "step_00000006",
        ]
        assert resolve_checkpoint(tmp_path) == manager.latest()
        assert resolve_checkpoint(manager.latest() / WEIGHTS_FILE) == manager.latest()

    def test_refuses_non_finite_weights(self, tmp_path, tiny_config):
        loss = make_loss(tiny_config, "dlam")
        with torch.no_grad():
            next(loss.parameters()).view(-1)[0] = float("nan")
        with pytest.raises(FloatingPointError, match="refusing to write the step-3 checkpoint"):
            CheckpointManager(tmp_path).save(
                3, model=loss, trainer_state={}, config={}, variant="x"
            )
        assert not any(tmp_path.glob("step_*"))

    def test_trainer_state_loads_weights_only(self, tmp_path, tiny_config):
        _, path = save_run(tmp_path, tiny_config)
        state = load_trainer_state(path)
        assert state["step"] == 7 and "optimizer" in state and "state" in state["optimizer"]


class TestLoadPretrained:
    def test_round_trip_gives_identical_outputs(self, tmp_path, tiny_config):
        loss, _ = save_run(tmp_path, tiny_config)
        pre = load_pretrained(tmp_path)
        assert (pre.variant, pre.step, pre.config, pre.model_config) == (
            "dlam",
            7,
            {"seed": 3},
            tiny_config,
        )
        assert pre.spec.learn_rho and pre.rho == pytest.approx(float(loss.rho.detach()))
        assert pre.loss.composition.coef == 0.05
        source, target = torch.rand(2, 2, 3, 16, 16).unbind(0)
        loss.eval()
        for a, b in zip(loss.encoder(source, target), pre.encoder(source, target), strict=True):
            assert torch.equal(a, b)
        loc = torch.randn(2, tiny_config.num_latents, tiny_config.latent_dim)
        decoded = pre.decoder(source, loc)
        assert torch.equal(loss.decoder(source, loc), decoded)
        # a fresh decoder returns 0.5 everywhere: the restored one must not
        fresh = make_loss(tiny_config, "dlam", **LOSS_OPTIONS).eval()
        assert (fresh.decoder(source, loc) - decoded).abs().amax() > 1e-3
        batch = TensorDict({"pixels": torch.rand(2, 3, 3, 16, 16)}, [2])
        expected, actual = loss(batch), pre.loss(batch)
        for key in expected.keys():
            assert torch.equal(expected[key], actual[key]), key

    def test_vq_codebook_round_trip(self, tmp_path, tiny_config):
        config = ModelConfig(**{**tiny_config.to_dict(), "quantize": True, "num_codes": 8})
        loss, _ = save_run(tmp_path, config, variant="lam")
        pre = load_pretrained(tmp_path)
        assert torch.equal(
            pre.encoder.quantizer.codebook.weight, loss.encoder.quantizer.codebook.weight
        )


class TestRefusal:
    @pytest.fixture
    def checkpoint(self, tmp_path, tiny_config) -> Path:
        return save_run(tmp_path / "run", tiny_config)[1]

    def test_truncated_weights(self, checkpoint):
        weights = checkpoint / WEIGHTS_FILE
        weights.write_bytes(weights.read_bytes()[:1000])
        with pytest.raises(CheckpointError, match="model.safetensors is truncated"):
            load_pretrained(checkpoint)

    def test_corrupt_state(self, checkpoint):
        state = checkpoint / STATE_FILE
        data = bytearray(state.read_bytes())
        data[len(data) // 2] ^= 0xFF
        state.write_bytes(bytes(data))
        with pytest.raises(CheckpointError, match="trainer.pt is corrupt"):
            load_trainer_state(checkpoint)

    def test_unsafe_pickle_is_refused_even_with_a_matching_manifest(self, checkpoint):
        torch.save(
            {"format": "dlam-pretrain-checkpoint", "payload": Path("x")}, checkpoint / STATE_FILE
        )
        _rehash(checkpoint, STATE_FILE)
        with pytest.raises(CheckpointError, match="cannot be read safely"):
            load_trainer_state(checkpoint)

    def test_foreign_directory(self, tmp_path):
        foreign = tmp_path / "foreign"
        foreign.mkdir()
        save_file({"weight": torch.zeros(3)}, foreign / WEIGHTS_FILE)
        with pytest.raises(CheckpointError, match="not a dlam pretraining checkpoint"):
            load_pretrained(foreign)
        with pytest.raises(CheckpointError, match="does not exist"):
            load_pretrained(tmp_path / "missing")

    def test_foreign_manifest_format(self, checkpoint):
        manifest = json.loads((checkpoint / MANIFEST_FILE).read_text())
        manifest["format"] = "someone-else"
        (checkpoint / MANIFEST_FILE).write_text(json.dumps(manifest))
        with pytest.raises(CheckpointError, match="manifest format is 'someone-else'"):
            load_pretrained(checkpoint)

    def test_foreign_safetensors_with_matching_manifest(self, checkpoint):
        save_file({"weight": torch.zeros(3)}, checkpoint / WEIGHTS_FILE)
        _rehash(checkpoint, WEIGHTS_FILE)
        with pytest.raises(CheckpointError, match="not written by dlam pretraining"):
            load_pretrained(checkpoint)

    def test_weights_of_another_model(self, checkpoint, tiny_config):
        wider = ModelConfig(**{**tiny_config.to_dict(), "width": 64})
        with pytest.raises(CheckpointError, match="do not fit this DLAMLoss"):
            load_weights(make_loss(wider, "dlam"), checkpoint)
        with pytest.raises(CheckpointError, match="do not fit"):
            load_weights(make_loss(tiny_config, "dlam_no_relations"), checkpoint)

    def test_dangling_latest(self, checkpoint):
        shutil.rmtree(checkpoint)
        with pytest.raises(CheckpointError, match="points at 'step_00000007'"):
            load_pretrained(checkpoint.parent.parent)


def _rehash(checkpoint: Path, name: str) -> None:
    """Make the manifest agree with a replaced file (a deliberate, not accidental, forgery)."""
    from dlam.training.checkpoint import _sha256

    manifest = json.loads((checkpoint / MANIFEST_FILE).read_text())
    path = checkpoint / name
    manifest["files"][name] = {"bytes": path.stat().st_size, "sha256": _sha256(path)}
    (checkpoint / MANIFEST_FILE).write_text(json.dumps(manifest))


class TestWeightsDigest:
    def test_matches_a_hash_of_the_state_dict_by_hand(self):
        from dlam.training.checkpoint import weights_digest

        torch.manual_seed(0)
        module = torch.nn.Linear(3, 2)
        reference = hashlib.sha256()
        for name in ("bias", "weight"):  # name order
            value = getattr(module, name).detach()
            reference.update(f"{name}|torch.float32|{list(value.shape)}\n".encode())
            reference.update(value.numpy().tobytes())
        assert weights_digest(module) == reference.hexdigest()

    def test_equal_weights_equal_digest_and_one_changed_weight_differs(self):
        from dlam.training.checkpoint import weights_digest

        torch.manual_seed(0)
        module = torch.nn.Sequential(torch.nn.Linear(3, 2), torch.nn.Linear(2, 1))
        copy = torch.nn.Sequential(torch.nn.Linear(3, 2), torch.nn.Linear(2, 1))
        copy.load_state_dict(module.state_dict())
        assert weights_digest(copy) == weights_digest(module)
        with torch.no_grad():
            copy[1].bias += 1e-7
        assert weights_digest(copy) != weights_digest(module)
        # a bf16 copy holds other bytes: not the same model
        assert weights_digest(module.to(torch.bfloat16)) != weights_digest(copy)
