"""Chunk sampler pads, LatentTargetTransform against direct encoder calls, precomputed labels."""

from __future__ import annotations

import pytest
import torch
from policy_helpers import LENGTHS, VIEWS, save_pretrained, write_labels

from dlam.data.policy_dataset import LatentLabels, PolicyChunkSampler, frame_window_key
from dlam.envs import LatentTargetTransform
from dlam.keys import (
    ACTION_CHUNK_KEY,
    ACTION_IS_PAD_KEY,
    INSTRUCTION_KEY,
    image_key,
    latent_target_key,
)
from dlam.modules.tokenizer import frames_to_float
from dlam.recipes.label import label_dataset
from dlam.training import load_pretrained

H = 3


class TestPolicyChunkSampler:
    def test_windows_and_pads_at_episode_end(self, tiny_dataset):
        sampler = PolicyChunkSampler(
            tiny_dataset, horizon=H, views=VIEWS, frame_windows=True, split=None
        )
        assert len(sampler) == sum(n - 1 for n in LENGTHS)
        assert sampler.instructions == ("Push the puck to the goal.", "Reach the goal position.")
        # the start T = 3 of episode 0 (length 6): pairs (3,4), (4,5) valid, (5,6) padded
        row = torch.tensor([3])
        batch = sampler.get(row)
        assert batch[ACTION_IS_PAD_KEY].tolist() == [[False, False, True]]
        actions = tiny_dataset.actions
        torch.testing.assert_close(batch[ACTION_CHUNK_KEY][0, :2], actions[3:5])
        torch.testing.assert_close(batch[ACTION_CHUNK_KEY][0, 2], actions[4])
        frames = tiny_dataset.frames(VIEWS[0])
        window = batch[frame_window_key(VIEWS[0])][0]
        assert window.shape == (H + 1, 3, 16, 16)
        assert torch.equal(window[:3], frames[3:6]) and torch.equal(window[3], frames[5])
        assert torch.equal(batch[image_key(VIEWS[0])][0], frames[3])
        assert list(batch[INSTRUCTION_KEY]) == ["Reach the goal position."]
        sample = sampler.sample(5)
        assert sample[ACTION_CHUNK_KEY].shape == (5, H, 4) and sample.batch_size == (5,)


class TestLatentTargetTransform:
    def test_matches_direct_encoder_calls_and_ignores_later_frames(self, pretrained_path):
        encoder = load_pretrained(pretrained_path).encoder
        transform = LatentTargetTransform(encoder, VIEWS[:1], H)
        frames = torch.randint(0, 256, (2, H + 3, 3, 16, 16), dtype=torch.uint8)
        from tensordict import TensorDict

        td = TensorDict({frame_window_key(VIEWS[0]): frames}, [2])
        out = transform(td.clone())[latent_target_key(VIEWS[0])]
        assert out.shape == (2, H, 2, 4)
        with torch.no_grad():
            for h in range(H):
                loc, _ = encoder(frames_to_float(frames[:, h]), frames_to_float(frames[:, h + 1]))
                torch.testing.assert_close(out[:, h], loc, rtol=1e-4, atol=1e-5)
        later = frames.clone()
        later[:, H + 1 :] = 0  # frames past T + H must not matter
        torch.testing.assert_close(
            transform(TensorDict({frame_window_key(VIEWS[0]): later}, [2]))[
                latent_target_key(VIEWS[0])
            ],
            out,
        )
        assert not any(p.requires_grad for p in transform.encoder.parameters())

    def test_refuses_short_windows_and_env_steps(self, pretrained_path):
        from tensordict import TensorDict

        transform = LatentTargetTransform(load_pretrained(pretrained_path).encoder, VIEWS[:1], H)
        short = TensorDict({frame_window_key(VIEWS[0]): torch.zeros(1, H, 3, 16, 16)}, [1])
        with pytest.raises(ValueError, match="T >= H"):
            transform(short)
        with pytest.raises(RuntimeError, match="future frames"):
            transform._call(short)


class TestLabels:
    def test_labels_match_the_transform(self, tiny_dataset, pretrained_path, tmp_path):
        labels = label_dataset(
            pretrained_path, tiny_dataset.path, precision="fp32", progress=False, batch_size=5
        )
        assert labels.path.name == "data.latents"
        assert labels.meta["encoder"]["variant"] == "dlam"
        reopened = LatentLabels.load(labels.path)
        stops = [e.stop - 1 for e in tiny_dataset.episodes]
        assert (~reopened.valid).nonzero().squeeze(-1).tolist() == stops
        sampler = PolicyChunkSampler(
            tiny_dataset, horizon=H, views=VIEWS, labels=reopened, frame_windows=True, split=None
        )
        batch = sampler.get(torch.arange(len(sampler)))
        transform = LatentTargetTransform(load_pretrained(pretrained_path).encoder, VIEWS, H)
        direct = transform(batch.exclude(*(latent_target_key(v) for v in VIEWS)))
        valid = ~batch[ACTION_IS_PAD_KEY]
        for v in VIEWS:
            torch.testing.assert_close(
                batch[latent_target_key(v)][valid],
                direct[latent_target_key(v)][valid],
                rtol=1e-4,
                atol=1e-5,
            )
            assert (batch[latent_target_key(v)][~valid] == 0).all()
        with pytest.raises(FileExistsError, match="overwrite"):
            label_dataset(pretrained_path, tiny_dataset.path, precision="fp32", progress=False)


@pytest.mark.parametrize(("step", "warned"), [(2, True), (4, False)])
def test_labelling_warns_of_an_unfinished_encoder(
    tiny_dataset, tmp_path, caplog, step, warned
) -> None:
    """A checkpoint short of its run's trainer.steps is labelled, with a warning naming both."""
    checkpoint = save_pretrained(
        tmp_path / "pretrain", step=step, run_config={"trainer": {"steps": 4}}
    )
    with caplog.at_level("WARNING", logger="dlam.eval.labelling"):
        labels = write_labels(checkpoint, tiny_dataset, views=[VIEWS[0]])
    assert labels.meta["encoder"]["step"] == step
    assert ("at step 2 of its run's 4" in caplog.text) is warned
