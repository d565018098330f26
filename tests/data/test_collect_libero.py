"""The collect recipe's LIBERO source on a real LIBERO-Object rollout (tiny: 32 px, 12 steps).

Tests that build an env need the ``libero`` extra and its set-up step; without them they skip
(as in ``tests/envs/test_libero_env.py``). The argument checks run without the extra. One
collected episode and one direct rollout of it: about 30 s on 2 busy cores (a LIBERO env takes
~10 s to build there).
"""

from __future__ import annotations

import pytest
import torch
from hydra import compose, initialize_config_dir

from dlam.data import LIBERO_FPS, collect_libero, episode_seed, load_dataset
from dlam.keys import ACTION_KEY, STATE_KEY, image_key
from dlam.recipes import CONFIG_DIR, collect

pytestmark = pytest.mark.mujoco

SUITE, TASK_ID = "libero_object", 0
TASK = f"{SUITE}/{TASK_ID}"
CAMERAS = ("agentview", "robot0_eye_in_hand")
RES = 32
STEPS = 12
SEED = 3


def _collect(path, **kwargs):
    return collect_libero(
        path,
        suite=SUITE,
        task_ids=[TASK_ID],
        episodes_per_task=1,
        cameras=CAMERAS,
        resolution=RES,
        max_episode_steps=STEPS,
        seed=SEED,
        progress=False,
        **kwargs,
    )


class _RecordingExpert:
    """The default expert factory, recording the init state of every env it acts in."""

    def __init__(self) -> None:
        self.init_states: list[int] = []

    def __call__(self, env):
        from dlam.envs import LiberoPickPlaceExpert

        self.init_states.append(env.init_state_id)
        return LiberoPickPlaceExpert.from_env(env)


def _direct_rollout():
    """Episode 0 of the collection, rolled directly: same preset, init state 0 and seed."""
    from dlam.envs import LIBERO_PRESETS, LiberoPickPlaceExpert, make_libero_env

    settings = {**LIBERO_PRESETS["default"], "seed": episode_seed(SEED, TASK, 0)}
    settings.update(
        cameras=CAMERAS, resolution=RES, render_size=RES, max_episode_steps=STEPS, privileged=True
    )
    env = make_libero_env(SUITE, TASK_ID, init_state_id=0, **settings)
    try:
        return env.rollout(STEPS, LiberoPickPlaceExpert.from_env(env), break_when_any_done=True)
    finally:
        env.close()


@pytest.fixture(scope="module")
def collected(tmp_path_factory, libero_extra):
    """``(dataset, expert factory)`` of a one-episode LIBERO-Object task-0 collection."""
    expert = _RecordingExpert()
    path = _collect(tmp_path_factory.mktemp("libero") / "object", make_expert=expert)
    return load_dataset(path), expert


class TestCollectLibero:
    def test_layout(self, collected):
        from dlam.envs import libero_suite_tasks

        dataset, expert = collected
        language = libero_suite_tasks(SUITE)[TASK_ID]
        assert expert.init_states == [0]  # episode 0 -> init state 0
        assert dataset.cameras == CAMERAS and dataset.resolution == (RES, RES)
        assert dataset.fps == LIBERO_FPS and dataset.tasks == (TASK,)
        [record] = dataset.episodes
        assert record.source == f"libero/{TASK}/0" and record.instruction == language
        assert record.success is False  # 12 steps are too few
        assert dataset.num_frames == record.length == STEPS
        for camera in CAMERAS:
            frames = dataset.frames(camera)
            assert frames.shape == (STEPS, 3, RES, RES) and frames.dtype == torch.uint8
            assert frames.float().std() > 1  # rendered, not blank
        assert dataset.actions.shape == (STEPS, 7) and dataset.states.shape == (STEPS, 8)
        # only cameras, action and state per frame: no privileged simulator state
        stored = {key for key in dataset.data.keys(True, True) if "image" not in key}
        assert {ACTION_KEY, STATE_KEY} <= stored
        assert not any(name in key for key in stored for name in ("object_pose", "object_grasped"))
        info = dataset.metadata["info"]
        assert info["source"] == "libero" and info["suite"] == SUITE
        assert info["preset"] == "default" and info["max_episode_steps"] == STEPS
        assert info["instructions"] == {TASK: language} and info["failed_episodes"] == 1

    def test_render_description(self, collected):
        """metadata["render"] describes the envs as built; the openpi evaluation with the same
        switches matches it, the plain openpi evaluation (shadows, 256 px) does not."""
        from types import SimpleNamespace

        from dlam.data.format import render_differences
        from dlam.eval.libero_benchmark import LiberoBenchmark

        dataset, _ = collected
        render = dataset.metadata["render"]
        assert render["simulator"] == "libero" and render["preset"] == "default"
        assert render["settings"] == {
            "shadows": False,
            "reflections": False,
            "render_size": [RES, RES],
        }
        for camera in CAMERAS:
            entry = render["cameras"][camera]
            assert entry["orientation"] == "rotate180" and entry["resolution"] == [RES, RES]
            assert len(entry["position"]) == 3 and len(entry["quaternion"]) == 4
        assert render["cameras"]["robot0_eye_in_hand"]["body"] != "world"  # on the hand
        policy = SimpleNamespace(config=SimpleNamespace(views=CAMERAS, image_size=RES))

        def evaluated(overrides):
            return LiberoBenchmark(
                protocol="openpi", suites=[SUITE], trials=1, task_ids=None,
                max_episode_steps=None, replan_every=None, env_overrides=overrides,
            ).render_description(policy)  # fmt: skip

        same = {"shadows": False, "reflections": False, "render_size": RES}
        assert render_differences(render, evaluated(same), CAMERAS) == []
        assert [
            line.split(":")[0] for line in render_differences(render, evaluated({}), CAMERAS)
        ] == [
            "settings.reflections",
            "settings.render_size",
            "settings.shadows",
        ]

    def test_matches_direct_rollout(self, collected):
        """The stored actions and frames are what the expert produced in a direct rollout."""
        dataset, _ = collected
        rollout = _direct_rollout()
        stored = dataset.episode(0)
        torch.testing.assert_close(stored[ACTION_KEY], rollout[ACTION_KEY], rtol=0, atol=0)
        torch.testing.assert_close(stored[STATE_KEY], rollout[STATE_KEY])
        for camera in CAMERAS:
            # osmesa renders a few edge pixels differently from one GL context to the next
            differ = stored[image_key(camera)] != rollout[image_key(camera)]
            assert differ.flatten(1).float().mean(1).max() < 0.02

    def test_sampled_init_states(self, collected, tmp_path):
        """init_states="sampled": a seeded placement instead of init state 0, recorded."""
        dataset, _ = collected
        sampled = load_dataset(_collect(tmp_path / "sampled", init_states="sampled"))
        assert sampled.metadata["info"]["init_state"] == "sampled (seeded)"
        assert dataset.metadata["info"]["init_state"] == "episode % num_init_states"
        fixed_frame, sampled_frame = (d.frames(CAMERAS[0])[0].float() for d in (dataset, sampled))
        assert (fixed_frame - sampled_frame).abs().mean() > 1.0  # the objects stand elsewhere

    def test_held_action_noise(self, collected, tmp_path):
        """The first noisy action is the clean expert's first action (same state) plus the
        first draw of the episode's seed, on the position dimensions only, then clipped; the
        levels are recorded (the holding is tested in tests/envs/test_expert_noise.py)."""
        dataset, _ = collected
        std = [0.1, 0.1, 0.1, 0.0, 0.0, 0.0, 0.0]
        noisy = load_dataset(
            _collect(tmp_path / "noisy", action_noise_std=std, action_noise_hold_steps=4)
        )
        info = noisy.metadata["info"]
        assert info["action_noise_std"] == std and info["action_noise_hold_steps"] == 4
        generator = torch.Generator().manual_seed(episode_seed(SEED, TASK, 0))
        draw = torch.randn((7,), generator=generator)
        clean, actions = dataset.episode(0)[ACTION_KEY], noisy.episode(0)[ACTION_KEY]
        expected = (clean[0] + torch.tensor(std) * draw).clamp(-1.0, 1.0)
        torch.testing.assert_close(actions[0], expected, rtol=0, atol=0)

    def test_finished_dataset_is_left_alone(self, collected):
        dataset, _ = collected
        expert = _RecordingExpert()
        assert _collect(dataset.path, make_expert=expert) == dataset.path
        assert expert.init_states == []


class TestLiberoConfigAndErrors:
    """The config and the argument checks (raised before any simulator or LIBERO import)."""

    def test_config(self, tmp_path):
        with initialize_config_dir(config_dir=CONFIG_DIR, version_base=None):
            cfg = compose(
                config_name="collect",
                overrides=["data=libero", f"data.path={tmp_path / 'lb'}", "data.suite=libero_10"],
            )
        assert cfg.data.source == "libero" and list(cfg.data.cameras) == list(CAMERAS)
        assert cfg.data.fps == LIBERO_FPS and cfg.data.max_episode_steps is None
        with pytest.raises(ValueError, match=r"No LIBERO expert for suite 'libero_10'.*object"):
            collect.run(cfg)
        assert not (tmp_path / "lb.incomplete").exists()

    @pytest.mark.parametrize(
        ("kwargs", "match"),
        [
            ({"suite": "libero_foo"}, "valid suites"),
            ({"suite": "libero_goal"}, "No LIBERO expert"),
            ({"task_ids": [10]}, r"\[0, 10\)"),
            ({"task_ids": [1, 1]}, "distinct"),
            ({"preset": "nope"}, "valid presets"),
            ({"init_states": "random"}, "'fixed' or 'sampled'"),
            ({"action_noise_std": -0.1}, "non-negative"),
            ({"action_noise_std": [0.1, 0.1]}, "LIBERO actions have 7"),
            ({"action_noise_hold_steps": 0}, "at least 1"),
        ],
    )
    def test_bad_arguments(self, tmp_path, kwargs, match):
        with pytest.raises(ValueError, match=match):
            collect_libero(tmp_path / "lb", **kwargs)
