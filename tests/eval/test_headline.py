"""docs/results/headline.json: the headline dict from a fake store, nulls for what it lacks, and
the committed file against the committed store."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from dlam.eval.headline import build_headline, departures, headline_json, render_matched
from dlam.experiments import Experiment
from dlam.experiments.spec import RunDefinition, RunSpec

#: Seed-indexed values of the fake pretrain store's dlam variant (lam: first entry only).
DLAM = {
    0: dict(gap=3.0, other=4.0, comp=0.5, op=0.75, rev=0.25, direct=21.0, cumul=19.0, sigma=1.0),
    1: dict(gap=4.0, other=5.0, comp=0.7, op=0.85, rev=0.35, direct=23.0, cumul=20.0, sigma=0.8),
}


def _metrics(v: dict[str, float], *, rho: float, distributional: bool, operator: bool) -> dict:
    band_3k5k = {
        "r_comp": v["comp"],
        "direct_psnr": v["direct"],
        "cumulative_psnr": v["cumul"],
        "copy_source_psnr": 16.0,
    }
    if operator:
        band_3k5k["r_comp_operator"] = v["op"]
    variance = (
        {"status": "ok", "sigma": {"mean": v["sigma"], "std_across_dims": v["sigma"] / 100}}
        if distributional
        else {"status": "skipped", "note": "point-valued variant: no σ to report"}
    )
    return {
        "model": {"rho": rho},
        "informativeness": {
            "gap_zero_db_mean": v["gap"],
            "gap_shuffled_db_mean": v["other"],
            "collapsed": False,
        },
        "bands": {"1k-2k": {"r_rev": v["rev"]}, "3k-5k": band_3k5k},
        "variance": variance,
        # per span 1k-3k, for the claims: R_comp is 0 at 1k for every model
        "relations": {
            "r_comp": {"mean": [0.0, v["comp"], v["comp"]]},
            "r_rev": {"mean": [v["rev"]] * 3},
        },
    }


def _task(successes: int, episodes: int = 4) -> dict:
    return {"episodes": episodes, "successes": successes, "success_rate": successes / episodes}


def _policy(tasks: dict[str, int], encoder: dict | None) -> dict:
    entries = {t: _task(k) for t, k in tasks.items()}
    rates = [e["success_rate"] for e in entries.values()]
    return {
        "protocol": "alam",
        "episodes_per_task": 4,
        "tasks": entries,
        "task_mean": sum(rates) / len(rates),
        "encoder": encoder,
    }


def _encoder(seed: int, gaps: dict[str, float] | None) -> dict:
    record = {
        "path": f"runs/pre/seed{seed}/dlam/checkpoints/step_00000800",
        "variant": "dlam",
        "step": 800,
        "label_gap": 10,
    }
    if gaps is not None:
        record["informativeness"] = {
            view: {"num_pairs": 64, "gap_zero_db": g, "collapsed": False}
            for view, g in gaps.items()
        }
    return record


def _policy_experiment(split: str) -> Experiment:
    """The fake store's policy experiment, its policies trained with ``split``."""
    run = RunSpec(output="runs/pol", policy_data="data/demo", policy_train=(split,))
    return Experiment(
        name="pol", kind="policy", title="Transfer section", description="", source="pol", run=run
    )


#: The fake store's dlam against action_only over seeds 0 and 1: reach 7/8 − 6/8 and push
#: 3/8 − 2/8 pooled, both +0.125 (no spread, so the t-interval is the point).
DLAM_VS_ACTION_ONLY = {
    "seeds": [0, 1],
    "tasks": 2,
    "mean_difference": 0.125,
    "t95": [0.125, 0.125],
    "better": 2,
    "worse": 0,
    "tied": 0,
}


def fake_store(store: Path) -> tuple[Experiment, ...]:
    """Two seeds of a pretrain experiment (``pre``: lam and dlam; seed 1 lacks dlam's
    operator residual) and two seeds of a policy experiment (``pol``: action_only and dlam on
    reach and push), with the experiments that describe them."""
    pre = store / "pre"
    pre.mkdir(parents=True)
    (pre / "run_info.json").write_text(
        json.dumps({"commit": "aaa1111", "dirty": False, "started": "2026-01-02T00:00:00Z"})
    )
    for seed, v in DLAM.items():
        metrics = {
            "lam": _metrics(DLAM[0], rho=0.0, distributional=False, operator=True),
            "dlam": _metrics(v, rho=0.01 * (seed + 1), distributional=True, operator=seed == 0),
        }
        (pre / f"seed{seed}.json").write_text(json.dumps({"metrics": metrics, "runs": {}}))
    pol = store / "pol"
    pol.mkdir()
    (pol / "run_info.json").write_text(
        json.dumps({"commit": "bbb2222", "dirty": True, "started": "2026-01-03T00:00:00Z"})
    )
    outcomes = {
        0: ({"reach": 4, "push": 1}, {"reach": 3, "push": 3}, {"corner2": 2.0, "gripperPOV": 3.0}),
        1: ({"reach": 2, "push": 1}, {"reach": 4, "push": 0}, {"corner2": 4.0, "gripperPOV": 5.0}),
    }
    for seed, (action_only, dlam, gaps) in outcomes.items():
        payload = {
            "results": {
                "action_only": _policy(action_only, None),
                "dlam": _policy(dlam, _encoder(0, gaps)),
            },
            "runs": {"action_only": {"steps": 300}, "dlam": {"steps": 300}},
        }
        (pol / f"seed{seed}.json").write_text(json.dumps(payload))
    collect = ("data.path=data/demo", "data.episodes_per_task=7")
    pretrain = ("data=metaworld", "model_size.fusion=early", "trainer.steps=10", "model.rev_coef=0")
    return (
        Experiment(
            name="pre",
            kind="pretrain",
            title="Pretraining section",
            description="",
            comparison=True,
            run=RunSpec(output="runs/pre", collect=collect, pretrain=pretrain),
        ),
        _policy_experiment("split=null"),
        Experiment(name="absent", kind="policy", title="No results", description="", source="x"),
    )


def _rounded(value: object) -> object:
    """``value`` with every float rounded to 12 decimals (the means are sums of binary
    fractions), so that nested dicts compare with ``==``."""
    if isinstance(value, float):
        return round(value, 12)
    if isinstance(value, dict):
        return {k: _rounded(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_rounded(v) for v in value]
    return value


def test_headline_of_a_fake_store(tmp_path) -> None:
    experiments = fake_store(tmp_path)
    lam = {
        "gap_zero_db": 3.0,
        "gap_other_db": 4.0,
        "r_comp_3k5k": 0.5,
        "r_comp_operator_3k5k": 0.75,
        "r_rev_1k2k": 0.25,
        "direct_psnr_3k5k": 21.0,
        "cumulative_psnr_3k5k": 19.0,
        "copy_psnr_3k5k": 16.0,
        "sigma_mean": None,  # a point variant: the variance report measures no σ
        "sigma_std_across_transitions": None,  # never measured
        "log_var_std_across_transitions": None,
        "sigma_uncertainty_spearman": None,  # no known uncertainty level in these windows
        "sigma_displacement_spearman": None,
        "sigma_std_across_dims": None,
        "rho": 0.0,
        "collapsed_seeds": 0,
        "variance_moved": None,  # no σ
        "rho_moved": False,
    }
    dlam = {
        "gap_zero_db": 3.5,  # (3 + 4) / 2
        "gap_other_db": 4.5,
        "r_comp_3k5k": 0.6,  # (0.5 + 0.7) / 2
        "r_comp_operator_3k5k": None,  # seed 1 lacks it
        "r_rev_1k2k": 0.3,
        "direct_psnr_3k5k": 22.0,
        "cumulative_psnr_3k5k": 19.5,
        "copy_psnr_3k5k": 16.0,
        "sigma_mean": 0.9,  # (1.0 + 0.8) / 2
        "sigma_std_across_transitions": None,
        "log_var_std_across_transitions": None,
        "sigma_uncertainty_spearman": None,
        "sigma_displacement_spearman": None,
        "sigma_std_across_dims": 0.009,  # (0.01 + 0.008) / 2
        "rho": 0.015,  # (0.01 + 0.02) / 2
        "collapsed_seeds": 0,
        "variance_moved": True,  # |0.9 - 1| is not below 0.05
        "rho_moved": False,  # |0.015| < 0.05
    }
    expected = {
        "commit": "bbb2222",  # the most recently started run's
        "pretrain": {
            "pre": {
                "section": "Pretraining section",
                "commit": "aaa1111",
                "dirty": False,
                "page": "pre.md",
                "seeds": [0, 1],
                "departures": ["model_size.fusion=early", "model.rev_coef=0"],
                "variants": {"lam": lam, "dlam": dlam},
                # dlam's residuals equal lam's in seed 0 and exceed them in seed 1
                "claims": [
                    {
                        "claim": "DLAM's R_comp is below LAM's at every span from 2k",
                        "verdict": "fails",
                        "seeds_better": 0,
                        "seeds": 2,
                    },
                    {
                        "claim": "DLAM's R_rev is below LAM's at every span",
                        "verdict": "fails",
                        "seeds_better": 0,
                        "seeds": 2,
                    },
                ],
            }
        },
        "transfer": {
            "pol": {
                "section": "Transfer section",
                "commit": "bbb2222",
                "dirty": True,
                "page": "pol.md",
                "protocol": "alam",
                "tasks": ["reach", "push"],
                "episodes_per_task": 4,
                "seeds": [0, 1],
                "demos_per_task": 7,
                "policy_steps": 300,
                "render_matched": None,  # the fake evaluations record no render check
                "policies": {
                    "action_only": {
                        "encoder": None,
                        "encoder_gap_db_at_label_gap": None,
                        # seed 0: (4/4 + 1/4) / 2 = 0.625; seed 1: (2/4 + 1/4) / 2 = 0.375
                        "success": 0.5,
                        "success_per_seed": [0.625, 0.375],
                        "episodes": 16,
                    },
                    "dlam": {
                        "encoder": "runs/pre/seed0/dlam",
                        # views (2 + 3) / 2 = 2.5 and (4 + 5) / 2 = 4.5, then over seeds
                        "encoder_gap_db_at_label_gap": 3.5,
                        # seed 0: (3/4 + 3/4) / 2 = 0.75; seed 1: (4/4 + 0/4) / 2 = 0.5
                        "success": 0.625,
                        "success_per_seed": [0.75, 0.5],
                        "episodes": 16,
                        "vs_action_only": DLAM_VS_ACTION_ONLY,
                    },
                },
            }
        },
    }
    assert _rounded(build_headline(tmp_path, experiments)) == expected


def test_headline_pairs_each_policy_with_action_only_on_the_seeds_both_hold(tmp_path) -> None:
    """A seed holding action_only alone joins its success, not dlam's paired comparison."""
    experiments = fake_store(tmp_path)
    payload = {"results": {"action_only": _policy({"reach": 0, "push": 0}, None)}, "runs": {}}
    (tmp_path / "pol" / "seed2.json").write_text(json.dumps(payload))
    policies = _rounded(build_headline(tmp_path, experiments))["transfer"]["pol"]["policies"]
    assert policies["action_only"]["success_per_seed"] == [0.625, 0.375, 0.0]
    # seeds 0 and 1 alone, as without seed 2 (pooled with seed 2's 0/4 and 0/4, action_only
    # would read 6/12 and 2/12: +0.375 and +0.208)
    assert policies["dlam"]["vs_action_only"] == DLAM_VS_ACTION_ONLY


def test_headline_nulls_what_the_store_lacks(tmp_path) -> None:
    """No label-time informativeness in one seed's encoder record, and a NaN task mean: both
    read ``null`` (the mean needs every seed), and the JSON holds no NaN."""
    experiments = fake_store(tmp_path)
    path = tmp_path / "pol" / "seed1.json"
    payload = json.loads(path.read_text())
    del payload["results"]["dlam"]["encoder"]["informativeness"]
    payload["results"]["action_only"]["task_mean"] = float("nan")
    path.write_text(json.dumps(payload))
    headline = build_headline(tmp_path, experiments)
    policies = headline["transfer"]["pol"]["policies"]
    assert policies["dlam"]["encoder_gap_db_at_label_gap"] is None
    assert policies["action_only"]["success"] is None
    assert policies["action_only"]["success_per_seed"] == [0.625, None]
    assert "NaN" not in headline_json(headline)
    assert json.loads(headline_json(headline)) == json.loads(json.dumps(headline))


def test_a_blocks_commit_is_that_of_its_seeds_and_policies(tmp_path) -> None:
    """The store's run_info is the latest gather's: a block names the commits that made its
    seeds (pretraining) or policies (transfer), each once, where they record one."""
    experiments = fake_store(tmp_path)
    seed0 = tmp_path / "pre" / "seed0.json"
    payload = json.loads(seed0.read_text())
    payload["made"] = {"commit": "ccc3333", "dirty": False}
    seed0.write_text(json.dumps(payload))
    seed1 = tmp_path / "pol" / "seed1.json"
    payload = json.loads(seed1.read_text())
    payload["runs"]["dlam"]["made"] = {"commit": "ddd4444", "dirty": False}
    payload["runs"]["action_only"]["made"] = {"commit": "ddd4444", "dirty": False}
    seed1.write_text(json.dumps(payload))
    headline = build_headline(tmp_path, experiments)
    # pre seed 1 records none: the store's run_info made it
    assert headline["pretrain"]["pre"]["commit"] == "ccc3333, aaa1111"
    assert headline["transfer"]["pol"]["commit"] == "bbb2222, ddd4444"  # seed 0's, then seed 1's
    assert headline["transfer"]["pol"]["dirty"] is True  # seed 0's policies: the store's


def test_demos_per_task_needs_every_episode_in_training(tmp_path) -> None:
    """A policy trained on a split of the episodes reports no demonstrations per task."""
    pre, pol, _ = fake_store(tmp_path)
    split = _policy_experiment("split=train")
    assert build_headline(tmp_path, (pre, pol))["transfer"]["pol"]["demos_per_task"] == 7
    assert build_headline(tmp_path, (pre, split))["transfer"]["pol"]["demos_per_task"] is None


def test_demos_per_task_of_an_action_only_experiment_reads_its_training_data(tmp_path) -> None:
    """No ``policy_data`` (no encoder labels): the demonstrations are those of the collection
    that wrote ``policy_train``'s ``data_path``, here the experiment's own collection."""
    _, _, _ = fake_store(tmp_path)
    run = RunSpec(
        output="runs/pol",
        collect=("data.path=runs/pol/data", "data.episodes_per_task=20"),
        policy_train=("data_path=runs/pol/data", "split=null"),
    )
    own = Experiment(
        name="pol", kind="policy", title="Transfer section", description="", source="pol", run=run
    )
    assert build_headline(tmp_path, (own,))["transfer"]["pol"]["demos_per_task"] == 20


def test_departures_are_the_model_overrides() -> None:
    run = RunSpec(
        output="o",
        pretrain=("data=x", "model_size.fusion=early", "optim.lr=1e-3"),
        run_overrides=("trainer.checkpoint_every=5", "model.comp_coef=0.01"),
    )
    experiment = Experiment(name="e", kind="pretrain", title="t", description="", run=run)
    assert departures(experiment) == ["model_size.fusion=early", "model.comp_coef=0.01"]
    made = Experiment(name="m", kind="pretrain", title="t", description="", made_by="e")
    assert departures(made) == []
    si, probe = "model.scale_invariant_relations=true", "model.prior_coef=0"
    runs = {
        "dlam": RunDefinition(variant="dlam", overrides=("trainer.steps=5", si)),
        "dlam_prior0": RunDefinition(variant="dlam", overrides=(si, probe)),
        "lam": RunDefinition(path="runs/elsewhere/lam"),  # linked: overrides not recorded here
    }
    probes = Experiment(
        name="p", kind="pretrain", title="t", description="", run=RunSpec(output="o", runs=runs)
    )
    # every trained run shares the scale-invariant relations; the prior switch is one run's probe
    assert departures(probes) == [si]


def test_headline_json_lists_scalars_on_one_line() -> None:
    text = headline_json({"a": {"seeds": [0, 1], "x": None, "b": []}, "c": "d"})
    assert (
        text
        == '{\n  "a": {\n    "seeds": [0, 1],\n    "x": null,\n    "b": []\n  },\n  "c": "d"\n}\n'
    )


def test_committed_headline_matches_its_metrics_files(monkeypatch) -> None:
    """docs/results/headline.json is exactly what `python -m dlam.recipes.results --no-gather`
    writes from the committed docs/results store."""
    root = Path(__file__).resolve().parents[2]
    path = root / "docs" / "results" / "headline.json"
    if not path.is_file():
        pytest.skip("no docs/results/headline.json in this checkout")
    monkeypatch.chdir(root)
    assert headline_json(build_headline(Path("docs/results"))) == path.read_text()


def test_render_matched_reads_every_evaluation_s_render_record() -> None:
    matched = {
        "render": {"evaluated": {}, "trained": {}, "mismatches": [], "mismatch_allowed": False}
    }
    moved = {"render": {"mismatches": ["cameras.corner2.position: trained a vs evaluation b"]}}
    assert render_matched([matched, matched]) is True
    assert render_matched([matched, moved]) is False
    assert render_matched([matched, {}]) is None  # an evaluation from before the check
    assert render_matched([moved, {}]) is False  # a recorded mismatch settles it


def test_a_study_without_a_dlam_run_counts_the_runs_whose_sigma_or_rho_moved() -> None:
    from dlam.eval.headline import _moved_cell

    block = {
        "variants": {
            "default": {"variance_moved": False, "rho_moved": False},
            "per_dim": {"variance_moved": True, "rho_moved": False},
            "mean_only": {"variance_moved": None, "rho_moved": False},  # σ fixed: not counted
        }
    }
    assert _moved_cell(block) == "σ in 1 of 2 runs (per_dim); ρ in 0 of 3 runs"
    block["variants"]["dlam"] = {"variance_moved": None, "rho_moved": True}
    assert _moved_cell(block) == "n/a / yes"
