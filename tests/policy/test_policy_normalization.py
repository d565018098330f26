"""Policy normalisation: statistics against numpy, the loss in normalised units, generation in the
data's units, and the statistics through a checkpoint."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch
from policy_helpers import LENGTHS, RES, VIEWS, actor_config, compose_train, write_labels

from dlam.data import EpisodeDataset, EpisodeDatasetWriter
from dlam.data.policy_dataset import LatentLabels, PolicyChunkSampler
from dlam.envs import metaworld_instruction
from dlam.keys import ACTION_CHUNK_KEY, ACTION_IS_PAD_KEY, STATE_KEY, latent_target_key
from dlam.modules import FlowMatchingActor
from dlam.modules.normalization import compute_feature_stats, latent_feature
from dlam.objectives.flow_matching import FlowMatchingLoss
from dlam.recipes.train_policy import run
from dlam.training import PolicyBatchStream, fit_normalizer, load_policy, read_checkpoint_config

H = 3


def start_rows(dataset: EpisodeDataset) -> np.ndarray:
    """Every frame but each episode's last: the rows chunk targets and states come from."""
    return np.concatenate([np.arange(e.start, e.stop - 1) for e in dataset.episodes])


def hand_stats(rows: np.ndarray) -> tuple[torch.Tensor, torch.Tensor]:
    """numpy mean and population std over the leading dimension, as float32 tensors."""
    return torch.from_numpy(rows.mean(0)).float(), torch.from_numpy(rows.std(0)).float()


def fixed_batch(dataset: EpisodeDataset, latent_scale: float = 0.003) -> dict:
    """Eight chunks of the tiny dataset with random small latent targets on both views."""
    sampler = PolicyChunkSampler(dataset, horizon=H, views=VIEWS, split=None)
    batch = sampler.get(torch.arange(8))
    g = torch.Generator().manual_seed(1)
    for view in VIEWS:
        batch.set(latent_target_key(view), torch.randn(8, H, 2, 4, generator=g) * latent_scale)
    return batch


def fixed_draw(loss: FlowMatchingLoss, batch) -> tuple[dict, torch.Tensor]:
    """Replace the loss's noise / time draw by fixed values; returns them."""
    g = torch.Generator().manual_seed(2)
    noise = {"action": torch.randn(8, H, 4, generator=g)}
    noise.update({v: torch.randn(8, H, 2, 4, generator=g) for v in VIEWS})
    tau = torch.rand(8, generator=g) * 0.9 + 0.05
    loss.draw = lambda targets, generator=None: (noise, tau)
    return noise, tau


#: Statistics far from (0, 1) for every feature of :func:`policy_helpers.actor_config`.
OFFSETS = {"action": (5.0, 10.0), "state": (-3.0, 4.0), "latent": (0.01, 0.003)}


def far_stats() -> dict:
    """Rows whose mean / std are the :data:`OFFSETS` per feature (exactly, by construction)."""
    unit = torch.tensor([-1.0, 1.0])  # mean 0, population std 1

    def rows(shape, mean, std):
        return (unit.view(2, *[1] * len(shape)).expand(2, *shape) * std + mean).clone()

    stats = {
        "action": compute_feature_stats(rows((4,), *OFFSETS["action"])),
        "state": compute_feature_stats(rows((4,), *OFFSETS["state"])),
    }
    for view in VIEWS:
        stats[latent_feature(view)] = compute_feature_stats(rows((2, 4), *OFFSETS["latent"]))
    return stats


def twin_actors(**overrides) -> tuple[FlowMatchingActor, FlowMatchingActor]:
    """A ``mean_std`` actor fitted to :func:`far_stats` and a ``none`` actor with its weights."""
    normalized = FlowMatchingActor(actor_config(normalization="mean_std", **overrides))
    normalized.normalizer.set_stats(far_stats())
    raw = FlowMatchingActor(actor_config(normalization="none", **overrides))
    result = raw.load_state_dict(normalized.state_dict(), strict=False)
    assert not result.missing_keys
    assert all(k.startswith("normalizer.") for k in result.unexpected_keys)
    return normalized.eval(), raw.eval()


def prenormalised(batch):
    """``batch`` with the action chunk, state and latent targets normalised by hand."""
    out = batch.clone()
    mean, std = OFFSETS["action"]
    out.set(ACTION_CHUNK_KEY, (batch[ACTION_CHUNK_KEY] - mean) / std)
    mean, std = OFFSETS["state"]
    out.set(STATE_KEY, (batch[STATE_KEY] - mean) / std)
    mean, std = OFFSETS["latent"]
    for view in VIEWS:
        out.set(latent_target_key(view), (batch[latent_target_key(view)] - mean) / std)
    return out


class TestStatistics:
    def test_sampler_stats_match_numpy(self, tiny_dataset):
        sampler = PolicyChunkSampler(tiny_dataset, horizon=H, views=VIEWS, split=None)
        stats = sampler.normalization_stats()
        assert set(stats) == {"action", "state"}
        rows = start_rows(tiny_dataset)
        assert stats["action"].count == len(rows) == sum(n - 1 for n in LENGTHS)
        for name, data in (("action", tiny_dataset.actions), ("state", tiny_dataset.states)):
            x = data.numpy()[rows].astype(np.float64)
            np.testing.assert_allclose(stats[name].mean.numpy(), x.mean(0), rtol=1e-5, atol=1e-6)
            np.testing.assert_allclose(stats[name].std.numpy(), x.std(0), rtol=1e-5)
            np.testing.assert_allclose(stats[name].min.numpy(), x.min(0), rtol=1e-6)
            np.testing.assert_allclose(stats[name].max.numpy(), x.max(0), rtol=1e-6)

    def test_label_stats_match_numpy_and_reach_the_sampler(self, tiny_dataset, pretrained_path):
        labels = write_labels(pretrained_path, tiny_dataset)
        stored = LatentLabels.load(labels.path).stats()
        valid = labels.valid.numpy()
        sampler = PolicyChunkSampler(tiny_dataset, horizon=H, views=VIEWS, labels=labels)
        from_sampler = sampler.normalization_stats()
        for view in VIEWS:
            z = labels.latents(view).numpy()[valid].astype(np.float64)
            s = stored[latent_feature(view)]
            assert s.count == valid.sum() == sum(n - 1 for n in LENGTHS)
            np.testing.assert_allclose(s.mean.numpy(), z.mean(0), rtol=1e-4, atol=1e-7)
            np.testing.assert_allclose(s.std.numpy(), z.std(0), rtol=1e-4)
            assert torch.equal(from_sampler[latent_feature(view)].std, s.std)
            rms = labels.meta["stats"]["rms_per_element"][view]
            assert rms == pytest.approx(float(np.sqrt((z**2).mean())), rel=1e-5)


class TestLossUnits:
    def test_none_reproduces_the_raw_loss(self, tiny_dataset):
        actor = FlowMatchingActor(actor_config(normalization="none"))
        loss = FlowMatchingLoss(actor, action_coef=1.0, latent_coef=1.0)
        batch = fixed_batch(tiny_dataset)
        noise, tau = fixed_draw(loss, batch)
        out = loss(batch)
        # the former loss, written out: per-element L1 to noise − x on the valid steps, raw values
        t = tau.view(-1, 1, 1)
        x = batch[ACTION_CHUNK_KEY]
        latents = {v: batch[latent_target_key(v)] for v in VIEWS}
        noisy = {v: t[..., None] * noise[v] + (1 - t[..., None]) * z for v, z in latents.items()}
        v_a, v_l = actor.velocity(
            actor.condition(batch), t * noise["action"] + (1 - t) * x, noisy, tau
        )
        valid = (~batch[ACTION_IS_PAD_KEY]).float()

        def l1(v, target):
            per_step = (v - target).abs().flatten(2).mean(-1)
            return (per_step * valid).sum() / valid.sum()

        torch.testing.assert_close(out["loss_action"], l1(v_a, noise["action"] - x))
        for view in VIEWS:
            expected = l1(v_l[view], noise[view] - latents[view])
            torch.testing.assert_close(out[f"loss_latent_{view}"], expected)

    def test_mean_std_trains_on_normalised_targets_and_state(self, tiny_dataset):
        normalized, raw = twin_actors()
        batch = fixed_batch(tiny_dataset, latent_scale=0.003)
        by_hand = prenormalised(batch)
        losses = {}
        for name, actor, data in (
            ("mean_std", normalized, batch),
            ("none_prenormalised", raw, by_hand),
            ("none_raw", raw, batch),
        ):
            loss = FlowMatchingLoss(actor)
            fixed_draw(loss, data)
            losses[name] = loss(data)
        for key in ("loss_action", *(f"loss_latent_{v}" for v in VIEWS)):
            torch.testing.assert_close(losses["mean_std"][key], losses["none_prenormalised"][key])
        # raw latents of RMS 0.003 have a velocity target ≈ the noise: a different loss
        for view in VIEWS:
            assert not torch.allclose(
                losses["mean_std"][f"loss_latent_{view}"], losses["none_raw"][f"loss_latent_{view}"]
            )


class TestGenerationUnits:
    def test_chunks_unnormalised_then_clipped_in_data_units(self, tiny_dataset):
        clip = 12.0
        normalized, raw = twin_actors(action_clip=clip)
        raw.config.action_clip = None
        batch = fixed_batch(tiny_dataset)
        action, latents = normalized.generate(batch, generator=torch.Generator().manual_seed(3))
        raw_action, raw_latents = raw.generate(
            prenormalised(batch), generator=torch.Generator().manual_seed(3)
        )
        mean, std = OFFSETS["action"]
        unclipped = raw_action * std + mean
        torch.testing.assert_close(action, unclipped.clamp(-clip, clip))
        assert (unclipped.abs() > clip).any() and (unclipped.abs() < clip).any()
        mean, std = OFFSETS["latent"]
        for view in VIEWS:
            torch.testing.assert_close(latents[view], raw_latents[view] * std + mean)


def write_offset_dataset(path: Path) -> EpisodeDataset:
    """Two tasks whose actions are 5 + 10·(±1) (+ 0.1-scale jitter): reach → ≈ 15, push → ≈ −5."""
    g = torch.Generator().manual_seed(0)
    with EpisodeDatasetWriter(
        path, cameras=list(VIEWS), resolution=RES, fps=10, heldout_fraction=0.0
    ) as writer:
        for task, sign in (("reach", 1.0), ("push", -1.0)) * 2:
            length = 8
            writer.add_episode(
                {
                    v: torch.randint(0, 256, (length, 3, RES, RES), generator=g, dtype=torch.uint8)
                    for v in VIEWS
                },
                task=task,
                actions=5.0 + 10.0 * (sign + 0.01 * torch.randn(length, 4, generator=g)),
                states=torch.randn(length, 4, generator=g),
                instruction=metaworld_instruction(task),
            )
    return EpisodeDataset.load(path)


def test_briefly_trained_policy_generates_in_data_units(tmp_path):
    """Overfit a tiny actor on normalised actions; its chunks must come back near 15 for reach and
    −5 for push: neither the normalised values (≈ ±1) nor the dataset mean (5) pass."""
    dataset = write_offset_dataset(tmp_path / "offset")
    sampler = PolicyChunkSampler(dataset, horizon=H, views=VIEWS[:1], split=None, seed=0)
    stream = PolicyBatchStream(sampler, global_batch_size=16)
    actor = FlowMatchingActor(
        actor_config(views=VIEWS[:1], latent_views=(), normalization="mean_std", action_clip=None)
    )
    description = fit_normalizer(actor, stream, None)
    assert description["features"]["action"]["count"] == 4 * 7
    loss = FlowMatchingLoss(actor)
    optimizer = torch.optim.Adam(actor.parameters(), lr=3e-3)
    for _ in range(200):
        total = loss(next(stream))["loss_action"]
        optimizer.zero_grad()
        total.backward()
        optimizer.step()
    actor.eval()
    for task, target in (("reach", 15.0), ("push", -5.0)):
        episode = next(e for e in dataset.episodes if e.task == task)
        rows = torch.nonzero((sampler._episode == episode.id), as_tuple=False).squeeze(-1)
        with torch.no_grad():
            action, _ = actor.generate(
                sampler.get(rows), generator=torch.Generator().manual_seed(0)
            )
        assert abs(float(action.mean()) - target) < 2.5, (task, float(action.mean()))


def test_checkpoint_round_trip_keeps_the_stats(tiny_dataset, pretrained_path, tmp_path):
    labels = write_labels(pretrained_path, tiny_dataset, gap=2, informativeness_pairs=6)
    summary = run(compose_train(tiny_dataset.path, tmp_path / "p", "trainer.steps=2"))
    loaded = load_policy(summary["checkpoint"])
    assert loaded.config.normalization == "mean_std"
    norm = loaded.actor.normalizer
    rows = start_rows(tiny_dataset)
    for name, data in (("action", tiny_dataset.actions), ("state", tiny_dataset.states)):
        mean, std = hand_stats(data.numpy()[rows].astype(np.float64))
        x = torch.zeros(1, *mean.shape)
        torch.testing.assert_close(norm.unnormalize(name, x)[0], mean, rtol=1e-5, atol=1e-6)
        torch.testing.assert_close(
            norm.unnormalize(name, x + 1)[0] - mean, std, rtol=1e-4, atol=1e-6
        )
    stored = labels.stats()
    for view in VIEWS:
        name = latent_feature(view)
        zero = torch.zeros(1, 2, 4)
        torch.testing.assert_close(norm.unnormalize(name, zero)[0], stored[name].mean)
        torch.testing.assert_close(
            norm.unnormalize(name, zero + 1)[0] - stored[name].mean,
            stored[name].scale(),
            rtol=1e-5,
            atol=1e-9,
        )
    _, saved = read_checkpoint_config(summary["checkpoint"])
    features = saved["normalization"]["features"]
    assert features[latent_feature(VIEWS[0])]["source"] == f"labels {labels.path}"
    assert features["action"]["count"] == len(rows)
    # the encoder record states the label gap and the measured gaps
    assert loaded.encoder["label_gap"] == 2
    for view in VIEWS:
        measured = labels.meta["informativeness"]["views"][view]
        record = loaded.encoder["informativeness"][view]
        assert record["gap_zero_db"] == measured["gap_zero_db"]
        assert record["gap_shuffled_db"] == measured["gap_shuffled_db"]
        assert record["num_pairs"] == 6
