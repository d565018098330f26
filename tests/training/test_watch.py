"""The pretraining watch: the fixed batch's grid and PSNR gaps every ``trainer.eval_every`` steps,
the "latent not used" warning, and training numbers unchanged by it."""

from __future__ import annotations

import logging
from pathlib import Path
from types import SimpleNamespace

import pytest
import torch
from eval.eval_fakes import AddDecoder, CopyDecoder
from hydra import compose, initialize_config_dir
from omegaconf import DictConfig, OmegaConf
from PIL import Image
from tensordict import TensorDict
from tiny_model import TINY_PRETRAIN_OVERRIDES

from dlam.data import EpisodeDatasetWriter, load_dataset
from dlam.eval import EvalModel, EvalSettings, evaluate, psnr
from dlam.eval.plots import reconstruction_grid
from dlam.modules import SourceConditionedDecoder, TransitionOutput
from dlam.modules.tokenizer import frames_to_float
from dlam.recipes import CONFIG_DIR
from dlam.recipes.pretrain import run
from dlam.training import TrainerConfig, load_pretrained, make_triplet_source, read_csv_scalars
from dlam.training.data import step_generator
from dlam.training.logging import log_image
from dlam.training.watch import LatentWatch, watch_windows
from dlam.variants import get_variant

#: A 16 px, width-32, one-block model on a small sprite video: a step takes milliseconds.
TINY = TINY_PRETRAIN_OVERRIDES
WARNING = "latent not used"
WATCH_LOGGER = "dlam.training.watch"


def compose_pretrain(output_dir: Path, *overrides: str) -> DictConfig:
    with initialize_config_dir(config_dir=CONFIG_DIR, version_base=None):
        return compose("pretrain", overrides=[*TINY, f"output_dir={output_dir}", *overrides])


@pytest.fixture(autouse=True)
def _restore_threads():
    threads = torch.get_num_threads()
    yield
    torch.set_num_threads(threads)


def curves(output_dir: Path, prefix: str) -> dict[str, dict[int, float]]:
    return {k: v for k, v in read_csv_scalars(output_dir, "logs").items() if k.startswith(prefix)}


def ignore_the_latent(monkeypatch: pytest.MonkeyPatch) -> None:
    """Every SourceConditionedDecoder decodes from z = 0, whatever the means."""
    forward = SourceConditionedDecoder.forward
    monkeypatch.setattr(
        SourceConditionedDecoder,
        "forward",
        lambda self, source, loc: forward(self, source, torch.zeros_like(loc)),
    )


class TestWatchedRun:
    def test_grid_and_gaps_at_every_eval_step_match_a_direct_computation(self, tmp_path):
        cfg = compose_pretrain(
            tmp_path, "trainer.steps=4", "trainer.eval_every=2", "trainer.checkpoint_every=2"
        )
        summary = run(cfg)
        logged = curves(tmp_path, "watch/")
        assert set(logged) >= {"watch/gap_zero_db", "watch/gap_shuffled_db"}
        assert all(sorted(curve) == [2, 4] for curve in logged.values())
        for step in (2, 4):
            png = tmp_path / f"logs/images/watch/reconstruction/step_{step:08d}.png"
            with Image.open(png) as image:
                assert image.format == "PNG" and min(image.size) > 16 * 4
        # The batch as the data layer draws it: 4 triplets with the generator of stream step 0.
        config = OmegaConf.to_container(cfg, resolve=True)
        stream = make_triplet_source(config["data"], image_size=16, batch_size=4, seed=0)
        batch = stream.batch_fn(4, step_generator(0, 0))
        frames = frames_to_float(batch["pixels"]).float()
        source, target = frames[:, 0], frames[:, 1]
        for step in (2, 4):
            pre = load_pretrained(tmp_path / f"checkpoints/step_{step:08d}")
            with torch.no_grad():
                z = pre.encoder(source, target)[0]
                true_z = psnr(pre.decoder(source, z), target).mean()
                zero_z = psnr(pre.decoder(source, torch.zeros_like(z)), target).mean()
            gap_zero = float(true_z - zero_z)
            assert logged["watch/gap_zero_db"][step] == pytest.approx(gap_zero, abs=1e-4)
            assert logged["watch/psnr_true_z"][step] == pytest.approx(float(true_z), abs=1e-4)
            # another window's z: the evaluation's shuffle on the same windows
            windows = TensorDict({"pixels": batch["pixels"], "episode": batch["episode"]}, [4])
            settings = EvalSettings(relation_spans=1, reconstruction_spans=1, bands={})
            info = evaluate(EvalModel.from_pretrained(pre), windows, settings).metrics[
                "informativeness"
            ]
            shuffled = logged["watch/gap_shuffled_db"][step]
            assert shuffled == pytest.approx(info["gap_shuffled_db_mean"], abs=1e-4)
        assert summary.metrics["watch/gap_zero_db"] == pytest.approx(gap_zero, abs=1e-4)

    def test_training_numbers_do_not_depend_on_the_watch(self, tmp_path):
        # source masking draws from the global RNG in training mode and the latent norm keeps a
        # running scale: a watch that consumed that RNG or left train mode would change the losses
        common = [
            "trainer.steps=4",
            "trainer.checkpoint_every=4",
            "model_size.decoder_source_mask_ratio=0.5",
            "model_size.decoder_latent_norm=true",
        ]
        run(compose_pretrain(tmp_path / "off", *common, "trainer.eval_every=0"))
        run(compose_pretrain(tmp_path / "on", *common, "trainer.eval_every=1"))
        off, on = curves(tmp_path / "off", "train/"), curves(tmp_path / "on", "train/")
        assert off and off == on
        assert not curves(tmp_path / "off", "watch/") and curves(tmp_path / "on", "watch/")
        a, b = load_pretrained(tmp_path / "off"), load_pretrained(tmp_path / "on")
        weights = b.loss.state_dict()
        for name, weight in a.loss.state_dict().items():
            assert torch.equal(weight, weights[name]), name

    def test_warns_when_the_decoder_ignores_z_and_resumes_the_count(
        self, tmp_path, monkeypatch, caplog
    ):
        ignore_the_latent(monkeypatch)
        common = ["trainer.steps=4", "trainer.eval_every=1", "trainer.checkpoint_every=2"]
        with caplog.at_level(logging.WARNING, logger=WATCH_LOGGER):
            run(compose_pretrain(tmp_path / "full", *common))
        warned = [r.getMessage() for r in caplog.records if WARNING in r.getMessage()]
        assert len(warned) == 2
        assert "at step 3" in warned[0] and "for 3 evaluations in a row since step 1" in warned[0]
        assert "at step 4" in warned[1] and "for 4 evaluations in a row since step 1" in warned[1]
        gaps = curves(tmp_path / "full", "watch/gap_zero_db")["watch/gap_zero_db"]
        assert gaps == dict.fromkeys((1, 2, 3, 4), 0.0)  # z = 0 decodes exactly as the true z
        # killed after step 2 (checkpointed), resumed: the count continues, the batch is the same
        caplog.clear()
        with caplog.at_level(logging.WARNING, logger=WATCH_LOGGER):
            run(compose_pretrain(tmp_path / "cut", *common, "trainer.stop_after=2"))
            assert not [r for r in caplog.records if WARNING in r.getMessage()]
            run(compose_pretrain(tmp_path / "cut", *common, "resume=true"))
        resumed = [r.getMessage() for r in caplog.records if WARNING in r.getMessage()]
        assert resumed == warned
        assert curves(tmp_path / "cut", "watch/") == curves(tmp_path / "full", "watch/")


# -- the watch on hand-built networks whose gaps are known -------------------------------------

SIZE = 8


class DifferenceEncoder:
    """``z(i → j) = O_j − O_i`` as ``[K = 3, d = SIZE²]`` (with :class:`AddDecoder`: exact)."""

    num_latents, latent_dim = 3, SIZE * SIZE

    def encode_pairs(self, frames: torch.Tensor, pairs: list[tuple[int, int]]) -> TransitionOutput:
        loc = torch.stack([(frames[:, j] - frames[:, i]).flatten(2) for i, j in pairs])
        return TransitionOutput(loc, torch.zeros_like(loc))


def fake_loss(decoder) -> SimpleNamespace:
    return SimpleNamespace(
        encoder=DifferenceEncoder(),
        decoder=decoder,
        variant=get_variant("alam"),
        rho=torch.tensor(0.0),
    )


def windows(num: int = 4) -> TensorDict:
    gen = torch.Generator().manual_seed(0)
    pixels = (torch.rand(num, 3, 3, SIZE, SIZE, generator=gen) * 255).round().to(torch.uint8)
    return TensorDict({"pixels": pixels, "episode": torch.arange(num)}, [num])


class TestLatentWatch:
    def test_copy_decoder_warns_after_patience_and_resets(self, caplog):
        watch = LatentWatch(windows(), min_gap_db=0.5, patience=3)
        copy, exact = fake_loss(CopyDecoder()), fake_loss(AddDecoder())
        steps = [(1, copy), (2, copy), (3, copy), (4, exact), (5, copy), (6, copy)]
        warned = []
        for step, loss in steps:
            caplog.clear()
            with caplog.at_level(logging.WARNING, logger=WATCH_LOGGER):
                values = watch(loss, step=step, logger=None)
            if loss is copy:
                assert values["watch/gap_zero_db"] == 0.0  # z is ignored: exactly no gap
            else:
                assert values["watch/gap_zero_db"] > 10.0  # exact with z, copy-source without
            if any(WARNING in r.getMessage() for r in caplog.records):
                warned.append(step)
        assert warned == [3]
        assert watch.state_dict() == {"low_count": 2, "low_since": 5}

    def test_no_warning_when_the_decoder_reads_z(self, caplog):
        watch = LatentWatch(windows(), min_gap_db=0.5, patience=1)
        with caplog.at_level(logging.WARNING, logger=WATCH_LOGGER):
            for step in range(1, 5):
                assert (
                    watch(fake_loss(AddDecoder()), step=step, logger=None)["watch/gap_zero_db"]
                    > 10.0
                )
        assert not [r for r in caplog.records if WARNING in r.getMessage()]
        assert watch.state_dict() == {"low_count": 0, "low_since": None}

    def test_state_round_trip(self):
        watch = LatentWatch(windows(), patience=2)
        watch.load_state_dict({"low_count": 1, "low_since": 4})
        assert (watch.low_count, watch.low_since) == (1, 4)
        watch.load_state_dict({})
        assert (watch.low_count, watch.low_since) == (0, None)

    def test_refusals(self):
        with pytest.raises(ValueError, match="at least 2 windows"):
            LatentWatch(windows(1))
        with pytest.raises(ValueError, match="patience"):
            LatentWatch(windows(), patience=0)
        with pytest.raises(ValueError, match="eval_windows"):
            TrainerConfig(eval_windows=1)
        with pytest.raises(ValueError, match="eval_every"):
            TrainerConfig(eval_every=-1)


def test_grid_rows_are_windows_and_columns_the_conditions():
    watch = LatentWatch(windows(3))
    _, examples = watch.measure(EvalModel(DifferenceEncoder(), AddDecoder(), "alam"))
    grid = reconstruction_grid(examples)
    pad = 1  # max(1, 8 // 16)
    assert grid.shape == (3 * SIZE + 2 * pad, 5 * SIZE + 4 * pad, 3)
    frames = frames_to_float(windows(3)["pixels"]).float()
    for w in range(3):
        top = w * (SIZE + pad)
        cell = [
            grid[top : top + SIZE, c * (SIZE + pad) : c * (SIZE + pad) + SIZE] for c in range(5)
        ]
        hwc = [frame.permute(1, 2, 0) for frame in (frames[w, 0], frames[w, 1])]
        torch.testing.assert_close(cell[0], hwc[0])  # source
        torch.testing.assert_close(cell[1], hwc[1])  # target
        torch.testing.assert_close(cell[2], hwc[1])  # true z: the exact decoder
        torch.testing.assert_close(cell[3], hwc[0])  # z = 0: the source


class FakeTensorboard:
    """Named as TorchRL's, so that :func:`log_image` takes it for TensorBoard."""

    def __init__(self) -> None:
        self.images = []
        self.experiment = SimpleNamespace(add_image=lambda *a, **k: self.images.append((a, k)))


def test_log_image_uses_tensorboard_images_and_declines_csv(tmp_path):
    FakeTensorboard.__name__ = "TensorboardLogger"
    logger = FakeTensorboard()
    image = torch.rand(4, 6, 3)
    assert log_image(logger, "watch/reconstruction", image, 7)
    ((args, kwargs),) = logger.images
    assert args[0] == "watch/reconstruction" and torch.equal(args[1], image)
    assert kwargs == {"global_step": 7, "dataformats": "HWC"}
    from torchrl.record.loggers.csv import CSVLogger

    assert not log_image(CSVLogger("logs", log_dir=str(tmp_path)), "x", image, 1)
    assert not log_image(None, "x", image, 1)


def write_dataset(path: Path, *, heldout_fraction: float) -> Path:
    """8 episodes of 12 frames, one camera; every pixel of frame t of episode e holds 16 e + t."""
    with EpisodeDatasetWriter(
        path, cameras=["cam"], resolution=8, fps=10, heldout_fraction=heldout_fraction
    ) as writer:
        for e in range(8):
            code = (16 * e + torch.arange(12)).to(torch.uint8)
            writer.add_episode({"cam": code[:, None, None, None].expand(12, 3, 8, 8)}, task="t")
    return path


@pytest.mark.parametrize(("fraction", "split"), [(0.25, "heldout"), (0.0, "train")])
def test_windows_come_from_the_heldout_split_when_there_is_one(tmp_path, fraction, split):
    data = {
        "source": "dataset",
        "path": str(write_dataset(tmp_path / "d", heldout_fraction=fraction)),
    }
    sampler = {"gaps": 2}
    stream = make_triplet_source(data, sampler=sampler, image_size=8, batch_size=4, seed=0)
    watched, origin = watch_windows(
        stream, data, sampler=sampler, image_size=8, num_windows=6, seed=0
    )
    again, _ = watch_windows(stream, data, sampler=sampler, image_size=8, num_windows=6, seed=0)
    assert torch.equal(watched["pixels"], again["pixels"])  # rebuilt identically (resume)
    assert origin.startswith("held-out" if split == "heldout" else "training data")
    code = watched["pixels"][:, :, 0, 0, 0].long()  # [W, 3]: 16 e + t
    episodes = code[:, 0] // 16
    assert torch.equal(watched["episode"], episodes)
    assert torch.equal(code[:, 1] - code[:, 0], torch.full((6,), 2))  # a, a + k, a + 2k
    expected = set(load_dataset(data["path"]).split(split).tolist())
    assert set(episodes.tolist()) <= expected
