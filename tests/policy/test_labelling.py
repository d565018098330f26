"""Latent labels at a gap, their informativeness against direct decoder calls, the label CLI, and
the on-the-fly encoder's latent statistics."""

from __future__ import annotations

import sys

import numpy as np
import pytest
import torch
from hydra import compose, initialize_config_dir
from policy_helpers import LENGTHS, VIEWS, actor_config, write_labels
from tensordict import TensorDict

from dlam.data.policy_dataset import LatentLabels, PolicyChunkSampler
from dlam.envs import LatentTargetTransform
from dlam.eval import EvalModel, evaluate, psnr
from dlam.eval.labelling import full_gap_pairs, label_informativeness, pair_windows
from dlam.eval.suite import EvalSettings
from dlam.modules import FlowMatchingActor
from dlam.modules.normalization import latent_feature
from dlam.modules.tokenizer import frames_to_float
from dlam.recipes import CONFIG_DIR
from dlam.recipes.label import main as label_main
from dlam.training import LatentSource, PolicyBatchStream, fit_normalizer, load_pretrained

GAP = 2
PAIRS = 8


def episode_last(dataset) -> torch.Tensor:
    """``[N]``: the last frame of every frame's episode."""
    last = torch.zeros(dataset.num_frames, dtype=torch.long)
    for e in dataset.episodes:
        last[e.start : e.stop] = e.stop - 1
    return last


class TestGapLabels:
    def test_rows_pair_frames_gap_apart_and_departure_is_recorded(
        self, tiny_dataset, pretrained_path
    ):
        labels = write_labels(
            pretrained_path, tiny_dataset, gap=GAP, informativeness_pairs=PAIRS, seed=3
        )
        meta = LatentLabels.load(labels.path).meta
        assert meta["gap"] == GAP and labels.gap == GAP
        assert len(meta["departures"]) == 1 and f"gap={GAP}" in meta["departures"][0]
        encoder = load_pretrained(pretrained_path).encoder
        rows = labels.valid.nonzero().squeeze(-1)
        targets = torch.minimum(rows + GAP, episode_last(tiny_dataset)[rows])
        assert (targets < rows + GAP).any()  # some targets are clamped to the episode's end
        for view in VIEWS:
            frames = frames_to_float(tiny_dataset.frames(view))
            with torch.no_grad():
                direct = encoder(frames[rows], frames[targets])[0]
            torch.testing.assert_close(labels.latents(view)[rows], direct, rtol=1e-4, atol=1e-5)

    def test_informativeness_matches_direct_decoder_calls(self, tiny_dataset, pretrained_path):
        labels = write_labels(
            pretrained_path, tiny_dataset, gap=GAP, informativeness_pairs=PAIRS, seed=3
        )
        info = labels.meta["informativeness"]
        assert info["status"] == "ok" and info["gap"] == GAP and info["seed"] == 3
        rows, episodes = full_gap_pairs(tiny_dataset.episodes, GAP, PAIRS, seed=3)
        stops = {e.id: e.stop for e in tiny_dataset.episodes}
        assert rows.numel() == PAIRS
        assert all(int(r) + GAP < stops[int(e)] for r, e in zip(rows, episodes, strict=True))
        pretrained = load_pretrained(pretrained_path)
        model = EvalModel.from_pretrained(pretrained, precision="fp32")
        for view in VIEWS:
            record = info["views"][view]
            frames = frames_to_float(tiny_dataset.frames(view))
            source, target = frames[rows], frames[rows + GAP]
            with torch.no_grad():
                z = pretrained.encoder(source, target)[0]
                true_z = psnr(pretrained.decoder(source, z), target).mean()
                zero_z = psnr(pretrained.decoder(source, torch.zeros_like(z)), target).mean()
            assert record["num_pairs"] == PAIRS
            assert record["psnr_true_z"] == approx(float(true_z))
            assert record["psnr_zero_z"] == approx(float(zero_z))
            assert record["gap_zero_db"] == approx(float(true_z - zero_z))
            assert record["psnr_copy_source"] == approx(float(psnr(source, target).mean()))
            # the evaluation's informativeness entry on the same pairs
            windows = TensorDict(
                {"pixels": pair_windows(tiny_dataset.frames(view), rows, GAP), "episode": episodes},
                batch_size=[PAIRS],
            )
            settings = EvalSettings(relation_spans=1, reconstruction_spans=1, seed=3, bands={})
            entry = evaluate(model, windows, settings).metrics["informativeness"]
            assert record["gap_shuffled_db"] == approx(entry["gap_shuffled_db_mean"])
            assert record["verdict"] == entry["verdict"]
        again = label_informativeness(model, windows["pixels"], episodes, seed=3)
        assert again == info["views"][VIEWS[-1]]

    def test_gap_one_is_the_paper_and_zero_pairs_skip(self, tiny_dataset, pretrained_path):
        labels = write_labels(pretrained_path, tiny_dataset)
        assert labels.meta["gap"] == 1 and labels.meta["departures"] == []
        assert labels.meta["informativeness"]["status"] == "skipped"


def approx(value: float):
    return pytest.approx(value, rel=1e-5, abs=1e-5)


def test_cli_writes_to_labels_path_and_prints_the_gaps(
    tiny_dataset, pretrained_path, tmp_path, monkeypatch, capsys
):
    with initialize_config_dir(config_dir=CONFIG_DIR, version_base=None):
        cfg = compose("label", overrides=["checkpoint=c", "data_path=d", "labels_path=l"])
    assert cfg.labels_path == "l" and "out_path" not in cfg and cfg.gap == 1
    out = tmp_path / "elsewhere.latents"
    monkeypatch.setattr(
        sys,
        "argv",
        [
            "label",
            f"checkpoint={pretrained_path}",
            f"data_path={tiny_dataset.path}",
            f"labels_path={out}",
            "gap=3",
            "informativeness.num_pairs=4",
            "precision=fp32",
            "progress=false",
        ],
    )
    label_main()
    labels = LatentLabels.load(out)
    lines = capsys.readouterr().out.strip().splitlines()
    assert lines[-1] == str(out)
    decodes, probes = lines[: len(VIEWS)], lines[len(VIEWS) : -1]
    for view, line, probe in zip(VIEWS, decodes, probes, strict=True):
        record = labels.meta["informativeness"]["views"][view]
        assert line.startswith(f"{view} (gap 3, 4 pairs)")
        assert f"(gap {record['gap_zero_db']:+.2f} dB)" in line
        r2 = labels.meta["action_probe"]["views"][view]["r2_mean"]
        assert probe.startswith(f"{view} (gap 3): action probe R² {r2:.3f}")


def test_encoder_source_latent_stats_weight_rows_by_chunk_steps(
    tiny_dataset, pretrained_path, tmp_path
):
    """With the on-the-fly encoder, the latent statistics cover every valid step of the drawn
    chunks: every start row here (fewer than 256), so label row r counts min(H, r − start + 1)
    times."""
    horizon = 3
    labels = write_labels(pretrained_path, tiny_dataset)
    transform = LatentTargetTransform(load_pretrained(pretrained_path).encoder, VIEWS, horizon)
    sampler = PolicyChunkSampler(
        tiny_dataset, horizon=horizon, views=VIEWS, frame_windows=True, split=None
    )
    stream = PolicyBatchStream(sampler, global_batch_size=4, transform=transform)
    actor = FlowMatchingActor(actor_config(normalization="mean_std"))
    source = LatentSource(None, transform, {}, (2, 4))
    description = fit_normalizer(actor, stream, source)
    weights = np.zeros(tiny_dataset.num_frames)
    for e in tiny_dataset.episodes:
        for r in range(e.start, e.stop - 1):
            weights[r] = min(horizon, r - e.start + 1)
    assert description["features"][latent_feature(VIEWS[0])]["count"] == weights.sum()
    for view in VIEWS:
        z = labels.latents(view).numpy().reshape(tiny_dataset.num_frames, -1).astype(np.float64)
        mean = (z * weights[:, None]).sum(0) / weights.sum()
        got = actor.normalizer.unnormalize(latent_feature(view), torch.zeros(2, 4)).flatten()
        np.testing.assert_allclose(got.numpy(), mean, rtol=1e-3, atol=1e-5)
    assert sum(LENGTHS) == tiny_dataset.num_frames


def test_probe_cli_finds_labels_below_a_folder_and_reprints_the_recorded_probe(
    tiny_dataset, pretrained_path, capsys
):
    from dlam.eval.label_probe import action_probe_lines
    from dlam.eval.label_probe import main as probe_main

    labels = write_labels(pretrained_path, tiny_dataset, gap=GAP)
    recorded = labels.meta["action_probe"]
    assert recorded["status"] == "ok" and set(recorded["views"]) == set(VIEWS)
    probe_main([str(labels.path.parent)])
    lines = capsys.readouterr().out.strip().splitlines()
    assert lines[0].startswith(f"{labels.path}: dlam encoder ")
    assert [line.strip() for line in lines[1:]] == action_probe_lines(labels.meta)
    with pytest.raises(SystemExit):
        probe_main([str(tiny_dataset.path)])  # no labels there
