"""The pretraining recipe end to end: every variant, resume-after-kill, DDP, the NaN guard."""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import torch
import yaml
from hydra import compose, initialize_config_dir
from omegaconf import DictConfig, OmegaConf
from tiny_model import TINY_PRETRAIN_OVERRIDES

from dlam.modules import MODEL_PRESETS, ModelConfig, build_model
from dlam.objectives import DLAMLoss
from dlam.recipes import CONFIG_DIR
from dlam.recipes.pretrain import run
from dlam.training import (
    CheckpointError,
    NonFiniteLossError,
    load_pretrained,
    make_model_config,
    read_checkpoint_config,
    read_csv_scalars,
)
from dlam.variants import VARIANTS

#: A 16 px, width-32, one-block model on a small sprite video: a step takes milliseconds.
TINY = TINY_PRETRAIN_OVERRIDES

LOG_DIR = "logs"


def compose_pretrain(output_dir: Path, *overrides: str) -> DictConfig:
    with initialize_config_dir(config_dir=CONFIG_DIR, version_base=None):
        return compose("pretrain", overrides=[*TINY, f"output_dir={output_dir}", *overrides])


def train_curves(output_dir: Path) -> dict[str, dict[int, float]]:
    """The ``train/*`` CSV curves of a run (timings under ``perf/`` differ run to run)."""
    curves = read_csv_scalars(output_dir, LOG_DIR)
    return {name: curve for name, curve in curves.items() if name.startswith("train/")}


@pytest.fixture(autouse=True)
def _restore_threads():
    threads = torch.get_num_threads()
    yield
    torch.set_num_threads(threads)


class TestConfigs:
    def test_model_presets_are_the_model_size_group(self):
        names = {p.stem for p in (Path(CONFIG_DIR) / "model_size").glob("*.yaml")}
        assert list(MODEL_PRESETS) == ["cpu", "paper"] and set(MODEL_PRESETS) == names
        assert all(isinstance(config, ModelConfig) for config in MODEL_PRESETS.values())

    @pytest.mark.parametrize("name", ["cpu", "paper"])
    def test_model_size_group_composes_to_preset(self, name):
        """The group as hydra composes it, read as the recipe reads it."""
        with initialize_config_dir(config_dir=CONFIG_DIR, version_base=None):
            cfg = compose("pretrain", overrides=[f"model_size={name}"])
        values = OmegaConf.to_container(cfg.model_size, resolve=True)
        assert make_model_config(values) == MODEL_PRESETS[name]

    def test_model_preset_values(self):
        cpu, paper = MODEL_PRESETS["cpu"], MODEL_PRESETS["paper"]
        assert cpu == ModelConfig()  # the CPU preset is the dataclass default
        sizes = ("image_size", "patch_size", "width", "encoder_depth", "decoder_depth")
        assert [getattr(paper, field) for field in sizes] == [224, 16, 768, 12, 12]
        assert (paper.num_heads, paper.num_latents, paper.latent_dim) == (12, 7, 128)
        assert (cpu.num_latents, cpu.latent_dim, cpu.width) == (4, 32, 192)
        for config in (cpu, paper):
            assert type(config.mlp_ratio) is float and type(config.log_var_min) is float
            assert type(config.image_size) is int and config.quantize is False

    @pytest.mark.parametrize("name", ["cpu", "paper"])
    def test_model_preset_builds(self, name):
        with torch.device("meta"):  # shapes only: the paper size without its memory
            encoder, decoder = build_model(MODEL_PRESETS[name], "dlam")
        width = MODEL_PRESETS[name].width
        for network in (encoder, decoder):
            assert sum(p.numel() for p in network.parameters()) > width * width

    def test_one_model_file_per_variant(self):
        names = {p.stem for p in (Path(CONFIG_DIR) / "model").glob("*.yaml")}
        assert names == set(VARIANTS)
        for name in names:
            values = yaml.safe_load((Path(CONFIG_DIR) / "model" / f"{name}.yaml").read_text())
            assert values["variant"] == name

    def test_defaults(self, tmp_path):
        with initialize_config_dir(config_dir=CONFIG_DIR, version_base=None):
            cfg = compose("pretrain")
        assert cfg.model.variant == "dlam"
        assert cfg.trainer.precision == "auto" and cfg.trainer.batch_size == 32
        assert cfg.optim.lr == 1e-4 and cfg.optim.weight_decay == 1e-4
        assert cfg.logger.backend == "csv" and cfg.data.source == "synthetic"
        assert cfg.model_size.image_size == 64


class TestSmoke:
    @pytest.mark.parametrize("variant", sorted(VARIANTS))
    def test_every_variant_trains_and_checkpoints(self, variant, tmp_path):
        summary = run(compose_pretrain(tmp_path, f"model={variant}", "trainer.steps=3"))
        assert summary.step == 3
        assert summary.checkpoint is not None and summary.checkpoint.name == "step_00000003"
        curves = train_curves(tmp_path)
        assert set(curves["train/loss"]) == {1, 2, 3}
        assert all(math.isfinite(v) for v in curves["train/loss"].values())
        terms = {k.split("/")[1] for k in curves if k.startswith("train/loss_")}
        assert terms == {k for k in _terms(variant)}
        assert {"train/rho", "train/sigma_mean", "train/grad_norm", "train/lr"} <= set(curves)
        assert (tmp_path / LOG_DIR / "scalars" / "perf" / "triplets_per_s.csv").is_file()
        pretrained = load_pretrained(tmp_path)
        assert pretrained.variant == variant and pretrained.step == 3
        _, saved = read_checkpoint_config(summary.checkpoint)
        assert saved["precision"] == {
            "requested": "fp32",
            "precision": "fp32",
            "device": "cpu",
            "reason": "requested fp32",
        }

    def test_auto_precision_is_resolved_and_recorded(self, tmp_path, fake_cpu):
        """``trainer.precision=auto`` on a (faked) AVX2-only CPU trains in fp32 and says why."""
        fake_cpu("avx2")
        summary = run(compose_pretrain(tmp_path, "trainer.steps=1", "trainer.precision=auto"))
        _, saved = read_checkpoint_config(summary.checkpoint)
        assert saved["precision"]["requested"] == "auto"
        assert saved["precision"]["precision"] == "fp32"
        assert "AVX2" in saved["precision"]["reason"]

    def test_vq_lam(self, tmp_path):
        run(compose_pretrain(tmp_path, "model=lam", "model_size.quantize=true", "trainer.steps=2"))
        assert "train/loss_vq" in train_curves(tmp_path)

    def test_existing_run_is_not_overwritten(self, tmp_path):
        run(compose_pretrain(tmp_path, "trainer.steps=3"))
        with pytest.raises(FileExistsError, match="resume=true"):
            run(compose_pretrain(tmp_path, "trainer.steps=3"))

    def test_resume_refuses_changed_config(self, tmp_path):
        run(compose_pretrain(tmp_path, "trainer.steps=4", "trainer.stop_after=3"))
        with pytest.raises(CheckpointError, match="optim.*lr"):
            run(compose_pretrain(tmp_path, "trainer.steps=4", "optim.lr=0.5", "resume=true"))


def _terms(variant: str) -> set[str]:
    spec = VARIANTS[variant]
    terms = {"loss_rec"}
    if spec.prior:
        terms.add("loss_prior")
    if spec.composition:
        terms.add("loss_comp")
    if spec.reversal:
        terms.add("loss_rev")
    return terms


class TestResume:
    # bf16 once, as a tiny correctness check (slow where bf16 is not native)
    @pytest.mark.parametrize(("precision", "log_every"), [("fp32", 1), ("fp32", 2), ("bf16", 2)])
    def test_resumed_curve_equals_uninterrupted(self, precision, log_every, tmp_path):
        common = [
            "trainer.steps=8",
            "trainer.checkpoint_every=3",
            f"trainer.log_every={log_every}",
            f"trainer.precision={precision}",
        ]
        run(compose_pretrain(tmp_path / "full", *common))
        # Stop after step 5 as a kill would: steps 4-5 are logged but not checkpointed.
        run(compose_pretrain(tmp_path / "cut", *common, "trainer.stop_after=5"))
        assert (tmp_path / "cut/checkpoints/latest").read_text().strip() == "step_00000003"
        run(compose_pretrain(tmp_path / "cut", *common, "resume=true"))
        full, cut = train_curves(tmp_path / "full"), train_curves(tmp_path / "cut")
        assert full.keys() == cut.keys()
        for name in full:
            assert cut[name] == full[name], name  # bit-for-bit, every logged step
        a, b = load_pretrained(tmp_path / "full"), load_pretrained(tmp_path / "cut")
        weights_b = b.loss.state_dict()
        for name, weight in a.loss.state_dict().items():
            assert torch.equal(weight, weights_b[name]), name

    def test_resume_after_sigkill(self, tmp_path):
        common = ["trainer.steps=60", "trainer.checkpoint_every=2", "trainer.precision=fp32"]
        run(compose_pretrain(tmp_path / "full", *common))
        cut = tmp_path / "cut"
        cmd = [sys.executable, "-m", "dlam.recipes.pretrain", *TINY, f"output_dir={cut}", *common]
        proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        try:
            deadline = time.monotonic() + 120
            while not (cut / "checkpoints/latest").is_file():
                if proc.poll() is not None or time.monotonic() > deadline:
                    pytest.fail(f"the run ended before its first checkpoint: {proc.stderr.read()}")
                time.sleep(0.05)
            os.kill(proc.pid, signal.SIGKILL)
        finally:
            proc.wait()
        run(compose_pretrain(cut, *common, "resume=true"))
        assert train_curves(cut) == train_curves(tmp_path / "full")


class TestNanGuard:
    def test_names_step_and_term_and_keeps_checkpoints_finite(self, tmp_path, monkeypatch):
        forward = DLAMLoss.forward
        calls = {"n": 0}

        def poisoned(self, tensordict):
            out = forward(self, tensordict)
            calls["n"] += 1
            if calls["n"] == 5:
                out.set("loss_comp", out["loss_comp"] * float("nan"))
            return out

        monkeypatch.setattr(DLAMLoss, "forward", poisoned)
        cfg = compose_pretrain(tmp_path, "trainer.steps=8", "trainer.checkpoint_every=2")
        with pytest.raises(NonFiniteLossError, match=r"step 5.*loss_comp=nan"):
            run(cfg)
        assert (tmp_path / "checkpoints/latest").read_text().strip() == "step_00000004"
        assert sorted(p.name for p in (tmp_path / "checkpoints").glob("step_*")) == [
            "step_00000002",
            "step_00000004",
        ]
        weights = load_pretrained(tmp_path).loss.state_dict().values()
        assert all(torch.isfinite(w).all() for w in weights if w.is_floating_point())

    def test_huge_learning_rate(self, tmp_path):
        cfg = compose_pretrain(
            tmp_path,
            "optim.lr=1e30",
            "optim.warmup_steps=0",
            "trainer.grad_clip=null",
            "trainer.steps=20",
        )
        with pytest.raises(NonFiniteLossError, match=r"non-finite loss at step \d+: .*="):
            run(cfg)


def test_compiled_objective_trains_the_eager_curve(tmp_path):
    """trainer.compile changes how, not what: the same curve and the same weights and buffers
    (the decoder's running scale is updated in place inside the compiled graph; it moves by
    ~2e-2 in these steps). Weights within 1e-4: Adam turns the rounding differences of
    near-zero gradients into updates of that size, a tenth of one step's lr."""
    common = [
        "trainer.steps=3",
        "trainer.precision=fp32",
        "trainer.log_every=1",
        "model_size.decoder_latent_norm=true",
    ]
    run(compose_pretrain(tmp_path / "eager", *common))
    run(compose_pretrain(tmp_path / "compiled", *common, "trainer.compile=true"))
    eager, compiled = train_curves(tmp_path / "eager"), train_curves(tmp_path / "compiled")
    for name in ("train/loss", "train/loss_rec", "train/loss_comp", "train/loss_rev"):
        for step, value in eager[name].items():
            assert compiled[name][step] == pytest.approx(value, rel=1e-4, abs=1e-7), (name, step)
    state = load_pretrained(tmp_path / "compiled").loss.state_dict()
    for name, tensor in load_pretrained(tmp_path / "eager").loss.state_dict().items():
        torch.testing.assert_close(state[name], tensor, rtol=1e-4, atol=1e-4, msg=name)


class TestDistributed:
    # with decoder_latent_norm the scale of the means is the global batch's only if the
    # processes sum their squares: on per-process halves the curves would differ
    @pytest.mark.parametrize("extra", [[], ["model_size.decoder_latent_norm=true"]])
    def test_two_processes_match_one(self, extra, tmp_path):
        common = ["trainer.steps=4", "trainer.precision=fp32", "trainer.batch_size=8", *extra]
        run(compose_pretrain(tmp_path / "single", *common))
        cmd = [
            sys.executable,
            "-m",
            "torch.distributed.run",
            "--standalone",
            "--nproc_per_node",
            "2",
            "-m",
            "dlam.recipes.pretrain",
            *TINY,
            *common,
        ]
        env = {**os.environ, "OMP_NUM_THREADS": "1"}
        # gloo's teardown was seen to hang once in ~13 runs (a destructor waiting on a worker
        # thread): one retry in a fresh directory keeps that known flake from failing CI, while a
        # run that fails or hangs twice still fails the test.
        for attempt in range(2):
            ddp_dir = tmp_path / f"ddp{attempt}"
            try:
                result = subprocess.run(
                    [*cmd, f"output_dir={ddp_dir}"],
                    capture_output=True,
                    text=True,
                    env=env,
                    timeout=240,
                )
                break
            except subprocess.TimeoutExpired:
                if attempt:
                    raise
        assert result.returncode == 0, result.stderr[-3000:]
        single, ddp = train_curves(tmp_path / "single"), train_curves(ddp_dir)
        assert single.keys() == ddp.keys()
        for name in ("train/loss", "train/loss_rec", "train/loss_comp", "train/rho"):
            for step, value in single[name].items():
                assert ddp[name][step] == pytest.approx(value, rel=1e-4, abs=1e-6), (name, step)
        ddp_model = load_pretrained(ddp_dir)
        assert ddp_model.config["trainer"]["batch_size"] == 8
        single_buffers = dict(load_pretrained(tmp_path / "single").loss.named_buffers())
        for name, buffer in ddp_model.loss.named_buffers():
            torch.testing.assert_close(buffer, single_buffers[name], rtol=1e-5, atol=1e-7)


def test_relation_warmup_resumes_exactly(tmp_path):
    """The warm-up ramp continues from the resumed step: the curve equals an uninterrupted run."""
    common = [
        "trainer.steps=8",
        "trainer.checkpoint_every=3",
        "trainer.log_every=1",
        "model.relation_warmup_steps=6",
    ]
    run(compose_pretrain(tmp_path / "full", *common))
    run(compose_pretrain(tmp_path / "cut", *common, "trainer.stop_after=5"))
    run(compose_pretrain(tmp_path / "cut", *common, "resume=true"))
    full, cut = train_curves(tmp_path / "full"), train_curves(tmp_path / "cut")
    assert "train/relation_scale" in full
    assert full == cut
