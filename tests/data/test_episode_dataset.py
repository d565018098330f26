"""EpisodeDatasetWriter / EpisodeDataset: round trip, resume, refusal of incomplete data."""

from __future__ import annotations

import hashlib
import json
import shutil

import pytest
import torch
from datagen import CAMERAS, RES, coded_frames, decode_camera, decode_index, write_coded_episodes
from tensordict import MemoryMappedTensor, TensorDict

from dlam.data import (
    DatasetFormatError,
    EpisodeDatasetWriter,
    IncompleteDatasetError,
    incomplete_path,
    load_dataset,
)
from dlam.keys import ACTION_KEY, STATE_KEY, image_key

LENGTHS = [5, 7, 3, 9]


def _writer(path, **kwargs):
    return EpisodeDatasetWriter(path, cameras=list(CAMERAS), resolution=RES, fps=10, **kwargs)


class TestRoundTrip:
    def test_frames_actions_and_table(self, make_dataset):
        dataset = make_dataset(LENGTHS, ["a", "b", "a", "b"])
        assert dataset.num_frames == sum(LENGTHS) and dataset.num_episodes == 4
        assert dataset.cameras == CAMERAS and dataset.resolution == (RES, RES)
        assert dataset.tasks == ("a", "b") and dataset.fps == 10
        for camera_index, camera in enumerate(CAMERAS):
            frames = dataset.frames(camera)
            assert isinstance(frames, MemoryMappedTensor)
            assert frames.shape == (sum(LENGTHS), 3, RES, RES) and frames.dtype == torch.uint8
            assert torch.equal(decode_index(frames), torch.arange(sum(LENGTHS)))
            assert (decode_camera(frames) == camera_index).all()
        assert torch.equal(dataset.actions[:, 0], torch.arange(sum(LENGTHS)).float())
        assert dataset.states.shape == (sum(LENGTHS), 1)
        start = 0
        for record, length in zip(dataset.episodes, LENGTHS, strict=True):
            assert (record.start, record.length) == (start, length)
            assert record.success == (length % 2 == 0)
            assert record.instruction == f"do {record.task}"
            assert record.split in ("train", "heldout")
            episode = dataset.episode(record.id)
            assert torch.equal(episode["step"], torch.arange(length))
            assert (episode["episode"] == record.id).all()
            assert dataset.episode_slice(record.id) == slice(start, start + length)
            start += length

    def test_tensordict_memmap_and_storage(self, make_dataset):
        dataset = make_dataset(LENGTHS)
        loaded = TensorDict.load_memmap(dataset.path / "frames")
        assert torch.equal(loaded.get(image_key("corner2")), dataset.frames("corner2"))
        storage = dataset.as_storage()
        assert len(storage) == dataset.num_frames
        assert storage.get(torch.tensor([3]))["step"].item() == 3

    def test_frames_only(self, make_dataset):
        dataset = make_dataset(LENGTHS, cameras=["video"], actions=False)
        assert not dataset.has_actions and dataset.actions is None and dataset.states is None
        assert ACTION_KEY not in dataset.data.keys() and STATE_KEY not in dataset.data.keys(True)

    def test_metadata_file(self, make_dataset):
        dataset = make_dataset(LENGTHS)
        meta = json.loads((dataset.path / "metadata.json").read_text())
        assert meta["format"] == "dlam-episodes" and meta["complete"] is True
        assert [e["length"] for e in meta["episodes"]] == LENGTHS
        assert not (dataset.path / "episodes.jsonl").exists()
        assert not incomplete_path(dataset.path).exists()


class TestBadInput:
    @pytest.fixture
    def writer(self, tmp_path):
        writer = _writer(tmp_path / "ds")
        yield writer
        writer.abort("test end")

    def test_unknown_camera(self, writer):
        with pytest.raises(KeyError, match="gripperPOV"):
            writer.add_episode(
                {"corner2": coded_frames(0, 3, 0), "top": coded_frames(0, 3, 1)}, task="a"
            )

    def test_wrong_resolution(self, writer):
        frames = {c: coded_frames(0, 3, 0, res=RES * 2) for c in CAMERAS}
        with pytest.raises(ValueError, match=r"\[T, 3, 8, 8\]"):
            writer.add_episode(frames, task="a")

    def test_wrong_dtype(self, writer):
        frames = {c: coded_frames(0, 3, 0).float() for c in CAMERAS}
        with pytest.raises(TypeError, match="uint8"):
            writer.add_episode(frames, task="a")

    def test_length_mismatch(self, writer):
        frames = {"corner2": coded_frames(0, 3, 0), "gripperPOV": coded_frames(0, 4, 1)}
        with pytest.raises(ValueError, match="disagree"):
            writer.add_episode(frames, task="a")
        frames = {c: coded_frames(0, 3, 0) for c in CAMERAS}
        with pytest.raises(ValueError, match="actions"):
            writer.add_episode(frames, task="a", actions=torch.zeros(4, 2))

    def test_actions_for_all_or_none(self, writer):
        frames = {c: coded_frames(0, 3, 0) for c in CAMERAS}
        writer.add_episode(frames, task="a", actions=torch.zeros(3, 2))
        with pytest.raises(ValueError, match="all\\s+episodes or none"):
            writer.add_episode(frames, task="a")
        with pytest.raises(ValueError, match="per-frame shape"):
            writer.add_episode(frames, task="a", actions=torch.zeros(3, 5))

    def test_bad_settings(self, tmp_path):
        with pytest.raises(ValueError, match="not allowed"):
            EpisodeDatasetWriter(tmp_path / "x", cameras=["a/b"], resolution=8, fps=10)
        with pytest.raises(ValueError, match="needs fps"):
            EpisodeDatasetWriter(tmp_path / "x", cameras=["a"], resolution=8)
        with pytest.raises(ValueError, match="heldout_fraction"):
            _writer(tmp_path / "x", heldout_fraction=1.5)

    def test_close_without_episodes(self, writer):
        with pytest.raises(ValueError, match="No episodes"):
            writer.close()

    def test_unknown_camera_and_split_on_load(self, make_dataset):
        dataset = make_dataset(LENGTHS)
        with pytest.raises(KeyError, match=r"'top'.*corner2"):
            dataset.frames("top")
        with pytest.raises(KeyError, match="valid splits"):
            dataset.split("val")
        with pytest.raises(IndexError, match="4 episodes"):
            dataset.episode_slice(4)


class TestContentDigest:
    def test_same_content_same_digest_anywhere(self, make_dataset, tmp_path):
        dataset = make_dataset(LENGTHS, ["a", "b", "a", "b"])
        again = make_dataset(LENGTHS, ["a", "b", "a", "b"])
        moved = tmp_path / "elsewhere"
        shutil.copytree(dataset.path, moved)
        digest = dataset.content_digest()
        assert len(digest) == 64
        assert again.content_digest() == digest
        assert load_dataset(moved).content_digest() == digest
        # reading in chunks of one frame hashes the same bytes
        assert dataset.content_digest(chunk_frames=1) == digest

    def test_digest_of_whole_arrays(self, make_dataset):
        dataset = make_dataset(LENGTHS)
        reference = hashlib.sha256()
        for key in sorted(dataset.data.keys(True, True), key=str):
            value = dataset.data.get(key)
            reference.update(f"{key}|{value.dtype}|{list(value.shape)}\n".encode())
            reference.update(value.numpy().tobytes())
        table = [e.to_json() for e in dataset.episodes]
        reference.update(json.dumps(table, sort_keys=True).encode())
        assert dataset.content_digest() == reference.hexdigest()

    def test_one_pixel_or_one_split_changes_it(self, make_dataset, tmp_path):
        dataset = make_dataset(LENGTHS)
        digest = dataset.content_digest()
        pixel = tmp_path / "pixel"
        shutil.copytree(dataset.path, pixel)
        image = pixel / "frames" / "observation" / "image" / "corner2.memmap"
        data = bytearray(image.read_bytes())
        data[-1] ^= 1
        image.write_bytes(bytes(data))
        assert load_dataset(pixel).content_digest() != digest
        split = tmp_path / "split"
        shutil.copytree(dataset.path, split)
        meta = json.loads((split / "metadata.json").read_text())
        first = meta["episodes"][0]
        first["split"] = "heldout" if first["split"] == "train" else "train"
        (split / "metadata.json").write_text(json.dumps(meta))
        assert load_dataset(split).content_digest() != digest


class TestIncompleteAndResume:
    def test_interrupted_write_is_refused_then_resumed(self, tmp_path):
        path = tmp_path / "ds"
        with pytest.raises(RuntimeError, match="crash"), _writer(path) as writer:
            write_coded_episodes(writer, LENGTHS[:2], ["a", "b"], actions=True)
            raise RuntimeError("crash")
        with pytest.raises(IncompleteDatasetError, match="resume=True"):
            load_dataset(path)
        with pytest.raises(IncompleteDatasetError, match="complete=false"):
            load_dataset(incomplete_path(path))
        with pytest.raises(FileExistsError, match="resume=True"):
            _writer(path)
        # A torn tail: bytes of a half-written episode and a half-written table row.
        pending = incomplete_path(path)
        with open(pending / "frames" / "observation" / "image" / "corner2.memmap", "ab") as f:
            f.write(b"\x01" * 100)
        with open(pending / "episodes.jsonl", "a") as f:
            f.write('{"id": 2, "ta')
        with EpisodeDatasetWriter(path, resume=True) as writer:
            assert writer.num_frames == sum(LENGTHS[:2]) and len(writer.episodes) == 2
            write_coded_episodes(writer, LENGTHS[2:], ["a", "b"], actions=True)
        dataset = load_dataset(path)
        assert [e.length for e in dataset.episodes] == LENGTHS
        assert torch.equal(decode_index(dataset.frames("corner2")), torch.arange(sum(LENGTHS)))

    def test_resume_with_other_settings(self, tmp_path):
        path = tmp_path / "ds"
        _writer(path).abort()
        with pytest.raises(ValueError, match="resolution"):
            EpisodeDatasetWriter(path, resolution=16, resume=True)

    def test_existing_dataset(self, make_dataset):
        dataset = make_dataset(LENGTHS)
        with pytest.raises(FileExistsError, match="overwrite=True"):
            _writer(dataset.path)
        with _writer(dataset.path, overwrite=True) as writer:
            write_coded_episodes(writer, [4, 4], ["a", "a"], actions=False)
        assert load_dataset(dataset.path).num_frames == 8

    def test_foreign_directories(self, tmp_path):
        with pytest.raises(DatasetFormatError, match="does not exist"):
            load_dataset(tmp_path / "missing")
        (tmp_path / "empty").mkdir()
        with pytest.raises(DatasetFormatError, match="metadata.json is missing"):
            load_dataset(tmp_path / "empty")
        (tmp_path / "other").mkdir()
        (tmp_path / "other" / "metadata.json").write_text('{"format": "lerobot"}')
        with pytest.raises(DatasetFormatError, match="'lerobot'"):
            load_dataset(tmp_path / "other")
