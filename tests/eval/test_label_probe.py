"""The labels' action probe: full-gap rows, summed-action targets, controls, the CLI."""

from __future__ import annotations

from types import SimpleNamespace

import pytest
import torch

from dlam.eval.action_probe import episode_split, linear_probe
from dlam.eval.label_probe import (
    CONTROLS,
    action_probe_lines,
    full_gap_rows,
    label_action_probe,
    labels_action_probe,
    pooled_frames,
)


def records(lengths: list[int]) -> list[SimpleNamespace]:
    out, start = [], 0
    for i, length in enumerate(lengths):
        out.append(SimpleNamespace(start=start, stop=start + length, id=i))
        start += length
    return out


def test_full_gap_rows_are_every_pair_inside_an_episode() -> None:
    rows, ids = full_gap_rows(records([5, 7, 2]), 3)
    # [0, 5): sources 0, 1; [5, 12): 5..8; [12, 14): none (shorter than the gap + 1)
    assert rows.tolist() == [0, 1, 5, 6, 7, 8]
    assert ids.tolist() == [0, 0, 1, 1, 1, 1]
    with pytest.raises(ValueError, match="gap must be >= 1"):
        full_gap_rows(records([5]), 0)


def summed_by_loop(actions: torch.Tensor, rows: torch.Tensor, gap: int) -> torch.Tensor:
    return torch.stack([actions[t : t + gap].double().sum(0) for t in rows.tolist()])


def test_a_label_that_is_the_summed_action_is_read_back_and_noise_is_not() -> None:
    """Labels made linearly from the summed action (a fixed random map, K·d = 6) score R² near
    1 on the held-out episodes; labels of independent noise score near 0 or below."""
    g = torch.Generator().manual_seed(0)
    episodes, gap = records([30] * 12), 4
    n = episodes[-1].stop
    actions = torch.randn(n, 3, generator=g)
    rows, ids = full_gap_rows(episodes, gap)
    mixing = torch.randn(3, 6, generator=g, dtype=torch.float64)
    informative = (summed_by_loop(actions, rows, gap) @ mixing).float().reshape(-1, 2, 3)
    probe = label_action_probe(informative, actions, rows, ids, gap)
    assert probe["r2_mean"] > 0.999 and probe["test_episodes"] == 6
    noise = torch.randn(rows.numel(), 2, 3, generator=g)
    assert label_action_probe(noise, actions, rows, ids, gap)["r2_mean"] < 0.05
    with pytest.raises(ValueError, match="feature rows"):
        label_action_probe(noise[:-1], actions, rows, ids, gap)


def test_controls_read_pixels_and_the_probe_needs_actions() -> None:
    """Frames whose brightness steps with the action: the frame difference over the gap is the
    summed action (R² near 1), the source frame alone says nothing of it."""
    g = torch.Generator().manual_seed(1)
    episodes, gap = records([40] * 10), 5
    n = episodes[-1].stop
    actions = torch.rand(n, 1, generator=g)
    level = torch.zeros(n)
    for r in episodes:  # frame t + 1 = frame t + 4 · a_t, from 20 at each episode's start
        level[r.start : r.stop] = 20 + 4 * torch.cat(
            [torch.zeros(1), actions[r.start : r.stop - 1, 0].cumsum(0)]
        )
    frames = level.round().clamp(0, 255).to(torch.uint8)[:, None, None, None].expand(n, 3, 16, 16)
    torch.testing.assert_close(pooled_frames(frames, size=2)[:, 0], frames[:, 0, 0, 0] / 255)
    latents = {"cam": torch.randn(n, 2, 2, generator=g)}
    pooled = {"cam": pooled_frames(frames)}
    probe = labels_action_probe(latents, actions, episodes, gap, pooled=pooled)
    controls = probe["views"]["cam"]["controls"]
    assert list(controls) == list(CONTROLS)
    # only the rounding to whole levels is lost: R² ≈ 1 − (2 / 12) / Var(4 · Σ a), Σ of 5 U(0, 1)
    assert controls["frame_difference"]["r2_mean"] == pytest.approx(
        1 - (2 / 12) / (16 * 5 / 12), abs=0.01
    )
    assert controls["source_frame"]["r2_mean"] < 0.1
    line = action_probe_lines({"action_probe": probe})[0]
    assert line.startswith(f"cam (gap 5): action probe R² {probe['views']['cam']['r2_mean']:.3f}")
    assert f"frame difference {controls['frame_difference']['r2_mean']:.3f}" in line
    skipped = labels_action_probe(latents, None, episodes, gap)
    assert skipped["status"] == "skipped" and "no actions" in skipped["note"]
    assert action_probe_lines({})[0].startswith("action probe: not measured")


def test_the_controls_probe_pixels_unscaled_and_the_label_scaled() -> None:
    """A pooled corner that is still on the fit episodes but for one level of flicker, and
    random on the held-out ones: each control is the unscaled ridge of its pixels (the label's
    features scaled in the mixed one), computed here through linear_probe directly; the scaled
    ridge, which magnifies the still corner, differs from it by orders of magnitude."""
    g = torch.Generator().manual_seed(1)
    episodes, gap = records([40] * 10), 5
    n = episodes[-1].stop
    actions = torch.rand(n, 1, generator=g)
    rows, ids = full_gap_rows(episodes, gap)
    fit = torch.isin(torch.arange(n) // 40, ids[episode_split(ids, seed=0)])
    frames = torch.randint(0, 256, (n, 3, 16, 16), generator=g, dtype=torch.uint8)
    corner = torch.where(fit, 100, torch.randint(0, 256, (n,), generator=g))
    corner[int(fit.nonzero()[7])] = 101
    frames[:, :, :2, :2] = corner.to(torch.uint8)[:, None, None, None]
    z = torch.randn(n, 2, 2, generator=g)
    pixels = pooled_frames(frames)
    probe = labels_action_probe({"cam": z}, actions, episodes, gap, pooled={"cam": pixels})
    target = summed_by_loop(actions, rows, gap)
    label = z[rows].flatten(1)
    mixed = torch.tensor([False] * pixels.shape[1] + [True] * label.shape[1])
    features = {
        "source_frame": (pixels[rows], False),
        "frame_difference": (pixels[rows + gap] - pixels[rows], False),
        "source_frame_and_label": (torch.cat([pixels[rows], label], 1), mixed),
    }
    controls = probe["views"]["cam"]["controls"]
    for name, (x, standardize) in features.items():
        expected = linear_probe(x, target, ids, standardize=standardize)["r2_mean"]
        assert controls[name]["r2_mean"] == pytest.approx(expected, rel=1e-9), name
    scaled = linear_probe(features["frame_difference"][0], target, ids)["r2_mean"]
    assert scaled < 10 * min(controls["frame_difference"]["r2_mean"], -1.0)
    assert probe["views"]["cam"]["r2_mean"] == pytest.approx(
        linear_probe(label, target, ids)["r2_mean"], rel=1e-9
    )
