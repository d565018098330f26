"""The collect recipe's robosuite source on real robosuite Lift rollouts (tiny: 32 px, 12 steps).

Needs the ``libero`` extra (robosuite 1.4); skips without it. One interrupted collection, its
resumed run and two direct rollouts: about 15 s on 2 busy cores.
"""

from __future__ import annotations

import pytest
import torch
from hydra import compose, initialize_config_dir

from dlam.data import (
    ROBOSUITE_FPS,
    IncompleteDatasetError,
    TripletSampler,
    collect_robosuite,
    episode_seed,
    load_dataset,
)
from dlam.data.policy_dataset import PolicyChunkSampler
from dlam.keys import image_key
from dlam.recipes import CONFIG_DIR, collect

pytestmark = pytest.mark.mujoco

CAMERAS = ("agentview", "robot0_eye_in_hand")
RES = 32
STEPS = 12
SEED = 3


def _direct_rollout(episode: int):
    """Episode ``episode`` of the collection, rolled directly with the same seed."""
    from dlam.envs import LiftExpertPolicy, make_robosuite_env

    env = make_robosuite_env(
        "Lift",
        cameras=CAMERAS,
        resolution=RES,
        max_episode_steps=STEPS,
        terminate_on_success=True,
        seed=episode_seed(SEED, "Lift", episode),
    )
    try:
        return env.rollout(STEPS, LiftExpertPolicy(), break_when_any_done=True)
    finally:
        env.close()


class _InterruptingExpert:
    """The default expert factory, raising KeyboardInterrupt on its ``fail_at``-th call."""

    def __init__(self, fail_at: int) -> None:
        self.calls, self.fail_at = 0, fail_at

    def __call__(self, task, env):
        from dlam.envs.robosuite_expert_success import make_expert

        self.calls += 1
        if self.calls == self.fail_at:
            raise KeyboardInterrupt
        return make_expert(task, env)


def _collect(path, **kwargs):
    return collect_robosuite(
        path,
        tasks=["Lift"],
        episodes_per_task=2,
        cameras=CAMERAS,
        resolution=RES,
        max_episode_steps=STEPS,
        seed=SEED,
        heldout_fraction=0.5,
        progress=False,
        **kwargs,
    )


@pytest.fixture(scope="module")
def lift_dataset(tmp_path_factory):
    """A 2-episode Lift dataset, collected with an interruption after episode 0 and resumed."""
    pytest.importorskip("robosuite")
    path = tmp_path_factory.mktemp("robosuite") / "lift"
    expert = _InterruptingExpert(fail_at=2)
    with pytest.raises(KeyboardInterrupt):
        _collect(path, make_expert=expert)
    with pytest.raises(IncompleteDatasetError, match="incomplete"):
        load_dataset(path)
    resumed = _collect(path, make_expert=expert)
    assert expert.calls == 3  # episode 0 once, episode 1 interrupted then redone
    return load_dataset(resumed)


class TestCollectRobosuite:
    def test_layout(self, lift_dataset):
        dataset = lift_dataset
        assert dataset.cameras == CAMERAS and dataset.resolution == (RES, RES)
        assert dataset.fps == ROBOSUITE_FPS and dataset.tasks == ("Lift",)
        assert [e.source for e in dataset.episodes] == ["robosuite/Lift/0", "robosuite/Lift/1"]
        assert all(e.instruction == "lift the red cube" for e in dataset.episodes)
        assert all(e.success is False for e in dataset.episodes)  # 12 steps are too few
        assert sorted(e.split for e in dataset.episodes) == ["heldout", "train"]
        n = dataset.num_frames
        assert n == 2 * STEPS
        for camera in CAMERAS:
            frames = dataset.frames(camera)
            assert frames.shape == (n, 3, RES, RES) and frames.dtype == torch.uint8
            assert frames.float().std() > 1  # rendered, not blank
        assert dataset.actions.shape == (n, 7) and dataset.states.shape == (n, 8)
        info = dataset.metadata["info"]
        assert info["source"] == "robosuite" and info["failed_episodes"] == 2
        assert info["max_episode_steps"] == {"Lift": STEPS} and info["terminate_on_success"]
        # recorded before the interruption and checked again by the resumed run
        render = dataset.metadata["render"]
        assert render["simulator"] == "robosuite"
        assert render["settings"] == {"shadows": False, "reflections": False}
        assert list(render["cameras"]) == list(CAMERAS)
        for entry in render["cameras"].values():
            assert entry["orientation"] == "flip" and entry["resolution"] == [RES, RES]

    def test_matches_direct_rollouts(self, lift_dataset):
        """The stored actions and frames are what the expert produced in a seeded rollout."""
        for episode in range(2):
            rollout = _direct_rollout(episode)
            stored = lift_dataset.episode(episode)
            torch.testing.assert_close(stored["action"], rollout["action"], rtol=0, atol=0)
            torch.testing.assert_close(
                stored["observation", "state"], rollout["observation", "state"]
            )
            for camera in CAMERAS:
                # osmesa renders a few edge pixels differently from one GL context to the next
                # (< 1 % of each frame here), so the frames are compared up to those
                differ = stored[image_key(camera)] != rollout[image_key(camera)]
                assert differ.flatten(1).float().mean(1).max() < 0.02
        # different seeds place the cube differently
        assert not torch.equal(lift_dataset.episode(0)["action"], lift_dataset.episode(1)["action"])

    def test_pretraining_and_policy_samplers_read_it(self, lift_dataset):
        triplets = TripletSampler(lift_dataset, batch_size=2, gaps=2, split=None, seed=0)
        batch = triplets.sample()
        assert batch["pixels"].shape[-3:] == (3, RES, RES)
        chunks = PolicyChunkSampler(lift_dataset, horizon=3, views=CAMERAS, split=None)
        assert chunks.instructions == ("lift the red cube",) and chunks.action_dim == 7
        assert chunks.sample(2)["vla_action", "chunk"].shape == (2, 3, 7)

    def test_finished_dataset_is_left_alone(self, lift_dataset):
        expert = _InterruptingExpert(fail_at=0)
        assert _collect(lift_dataset.path, make_expert=expert) == lift_dataset.path
        assert expert.calls == 0


class TestRobosuiteConfig:
    def test_config_and_unknown_task(self, tmp_path):
        with initialize_config_dir(config_dir=CONFIG_DIR, version_base=None):
            cfg = compose(
                config_name="collect",
                overrides=["data=robosuite", f"data.path={tmp_path / 'rs'}", "data.tasks=[Door]"],
            )
        assert cfg.data.source == "robosuite" and list(cfg.data.cameras) == list(CAMERAS)
        assert cfg.data.fps == ROBOSUITE_FPS and cfg.data.max_episode_steps is None
        with pytest.raises(ValueError, match=r"No robosuite expert for tasks \['Door'\].*Lift"):
            collect.run(cfg)
