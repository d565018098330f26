"""docs/RESULTS.md generation: seed aggregation, claim verdicts, gating, gather round trip."""

from __future__ import annotations

import json
import statistics

import pytest
from results_fakes import fake_metrics, write_experiment_seed

from dlam.eval.results import (
    ABLATION_VARIANTS,
    NOT_MOVED_RULE,
    Benchmark,
    SeedRun,
    acceptance,
    claim_checks,
    load_benchmark,
    render_benchmark,
    seed_cell,
)
from dlam.eval.results.pretrain_tables import variance_table
from dlam.recipes.results import StoreMismatch, gather_benchmark, render_pages


def two_seed_benchmark(*, collapsed: bool = False) -> Benchmark:
    """dlam vs alam: dlam's R_comp (0 at span 1 for both) is lower at every later span in seed 0,
    at 2 of 3 in seed 1."""
    seeds = []
    for seed, dlam_comp in ((0, [0.0, 0.2, 0.3, 0.4]), (1, [0.0, 0.2, 0.3, 0.9])):
        metrics = {
            "alam": fake_metrics(
                r_comp=[0.0, 0.5, 0.5, 0.5],
                r_rev=[1.0] * 4,
                psnr=[20.0] * 4,
                gap=4.0,
                collapsed=collapsed,
            ),
            "dlam": fake_metrics(
                r_comp=dlam_comp,
                r_rev=[0.5] * 4,
                psnr=[21.0 + seed] * 4,
                gap=3.5 - seed,
                collapsed=collapsed,
            ),
        }
        seeds.append(SeedRun(seed, metrics))
    return Benchmark("fake", {"hardware": "test"}, seeds)


def test_seed_cell_is_mean_and_sample_std() -> None:
    assert seed_cell([1.0, 2.0, 3.0]) == "2.000 ± 1.000"
    assert seed_cell([0.5], 2, signed=True) == "+0.50"
    assert seed_cell([]) == "n/a"


def test_span_claims_count_spans_on_the_mean_and_seeds() -> None:
    verdicts = dict(claim_checks(two_seed_benchmark()))
    # seed-mean dlam R_comp from span 2 = [0.2, 0.3, 0.65] < 0.5 at spans 2-3 only
    assert verdicts["DLAM's R_comp is below ALAM's at every span from 2k"] == (
        "partly: at 2/3 spans on the seed mean; at every span in 1/2 seeds"
    )
    assert verdicts["DLAM's R_rev is below ALAM's at every span"] == (
        "holds: at 4/4 spans on the seed mean; at every span in 2/2 seeds"
    )
    assert verdicts["DLAM's direct PSNR is above ALAM's at every span"].startswith("holds")


def test_acceptance_reads_the_seed_mean_and_names_the_seeds_below() -> None:
    bench = two_seed_benchmark()
    status = dict(acceptance(bench))
    assert status["alam: z-vs-z=0 gap ≥ 3 dB"] == "met in every seed"  # 4.0 dB in both
    # dlam: 3.5 and 2.5 dB, mean exactly 3.0
    assert status["dlam: z-vs-z=0 gap ≥ 3 dB"] == "met on the seed mean; below it in seed 1"
    assert status["dlam: R_rev (1k–2k) below 1 in every seed"] == "met"
    bench.seeds[0].metrics["dlam"]["informativeness"]["gap_zero_db_mean"] = float("nan")
    assert dict(acceptance(bench))["dlam: z-vs-z=0 gap ≥ 3 dB"] == "not met"  # 2.5 dB left
    one_seed = Benchmark("one", {}, bench.seeds[1:])
    assert dict(acceptance(one_seed))["alam: z-vs-z=0 gap ≥ 3 dB"] == "met"


def test_collapsed_benchmark_shows_no_paper_comparison() -> None:
    informative = render_benchmark(two_seed_benchmark(), title="t", description="d")
    collapsed = render_benchmark(two_seed_benchmark(collapsed=True), title="t", description="d")
    assert "### The paper's claims, checked" in informative
    assert "### Relation residuals" not in collapsed
    assert "Every variant collapsed" in collapsed
    # informativeness row of dlam: gaps 3.5 and 2.5 dB over two seeds
    assert "| dlam | 0/2 | +3.00 ± 0.71 |" in informative


def test_ablation_layout_needs_two_ablation_rows() -> None:
    bench = two_seed_benchmark()  # alam and dlam: one row of the ablation
    assert "### Ablation layout" not in render_benchmark(bench, title="t", description="d")
    for s in bench.seeds:
        s.metrics["dlam_rho0"] = s.metrics["alam"]
    rendered = render_benchmark(bench, title="t", description="d")
    assert "### Ablation layout" in rendered
    assert "| dlam_rho0 | 20.000 ± 0.000 |" in rendered
    # the ablation claims for the rows present: dlam's cumulative PSNR (3k-5k) is 21 and 22 dB
    # in the two seeds, dlam_rho0's (alam's metrics) 20 dB in both
    verdicts = dict(claim_checks(bench))
    assert verdicts["Ablation (3k–5k): full DLAM beats dlam_rho0 on cumulative PSNR"] == (
        "holds: Δ = +1.500 ± 0.707; better in 2/2 seeds"
    )
    assert not any("dlam_mean_only" in claim for claim in verdicts)


def test_ablation_claim_reports_paired_difference() -> None:
    seeds = []
    for seed, full_psnr in ((0, 21.0), (1, 23.0)):
        metrics = {
            v: fake_metrics(
                r_comp=[0.5] * 4, r_rev=[1.0] * 4, psnr=[20.0] * 4, gap=4.0, collapsed=False
            )
            for v in ("dlam_no_relations", "dlam_mean_only", "dlam_rho0")
        }
        metrics["dlam"] = fake_metrics(
            r_comp=[0.5] * 4, r_rev=[1.0] * 4, psnr=[full_psnr] * 4, gap=4.0, collapsed=False
        )
        seeds.append(SeedRun(seed, metrics))
    verdicts = dict(claim_checks(Benchmark("abl", {}, seeds)))
    # Δ cumulative PSNR over 3k-5k = +1 and +3 dB: mean 2, sample std √2
    assert verdicts["Ablation (3k–5k): full DLAM beats dlam_rho0 on cumulative PSNR"] == (
        "holds: Δ = +2.000 ± 1.414; better in 2/2 seeds"
    )
    assert verdicts["Ablation (3k–5k): full DLAM beats dlam_rho0 on R_comp"].startswith("fails")


def test_gather_and_render_round_trip(tmp_path) -> None:
    source = tmp_path / "runs" / "synthetic"
    write_experiment_seed(source, 0)

    store = tmp_path / "docs" / "results"
    assert gather_benchmark(source, store / "synthetic") == 1
    bench = load_benchmark(store / "synthetic")
    assert bench.seeds[0].runs["lam"]["wall_s"] == 200.0
    assert bench.extra_wall_s == {"evaluation": 30.0}
    files = render_pages(store, tmp_path / "docs" / "RESULTS.md")
    doc = files[store / "synthetic.md"]
    assert "| lam | 0/1 |" in doc
    assert "0.500 → 0.250" in doc  # first and last logged mean abs(μ)
    assert "| lam | 100 | 8 | 3.3 | 4.0 |" in doc  # 200 s; 100 · 8 / 200 triplets/s
    assert "wall time: 3.8 min in all (of which evaluation 0.5 min)" in doc


def test_gather_records_a_runs_threads_from_its_config(tmp_path) -> None:
    source = tmp_path / "runs" / "synthetic"
    write_experiment_seed(source, 0)
    config = source / "seed0" / "lam" / ".hydra" / "config.yaml"
    config.write_text(config.read_text().replace("trainer:\n", "trainer:\n  num_threads: 2\n"))
    gather_benchmark(source, tmp_path / "store")
    seed = load_benchmark(tmp_path / "store").seeds[0]
    assert seed.runs["lam"]["threads"] == 2
    # the session's run_info named no threads (its last invocation's): the runs' count stands
    assert seed.made["threads"] == 2


def session_info(commit: str, seeds: str, *, steps: str = "100", precision: str = "fp32") -> dict:
    return {
        "commit": commit,
        "started": f"2026-12-2{commit[-1]}T10:00:00Z",
        "hardware": "AMD EPYC, 2 cores, no GPU",
        "threads": 1,
        "torch": "2.13.0+cpu",
        "precision": {"precision": precision},
        "settings": {"steps": steps, "seeds": seeds, "reuse": f"made at {commit}"},
    }


def test_gather_keeps_the_seeds_an_earlier_session_made(tmp_path) -> None:
    store = tmp_path / "docs" / "results"
    earlier = tmp_path / "session1" / "synthetic"
    write_experiment_seed(earlier, 0, gap=4.0, info=session_info("aaaaaa1", "0"), evaluation="30")
    assert gather_benchmark(earlier, store / "synthetic") == 1
    # a store written before seeds carried their provenance: its run_info made them
    seed0 = json.loads((store / "synthetic" / "seed0.json").read_text())
    del seed0["made"]
    (store / "synthetic" / "seed0.json").write_text(json.dumps(seed0))
    (store / "synthetic" / "seed0_figure.png").write_bytes(b"seed 0")

    later = tmp_path / "session2" / "synthetic"  # the first session's run folders are gone
    write_experiment_seed(later, 1, gap=2.0, info=session_info("bbbbbb2", "1"), evaluation="90")
    assert gather_benchmark(later, store / "synthetic") == 1

    bench = load_benchmark(store / "synthetic")
    assert [s.seed for s in bench.seeds] == [0, 1]
    gaps = [s.metrics["lam"]["informativeness"]["gap_zero_db_mean"] for s in bench.seeds]
    assert gaps == [4.0, 2.0]
    assert [s.made["commit"] for s in bench.seeds] == ["aaaaaa1", "bbbbbb2"]
    assert [s.made["evaluation_wall_s"] for s in bench.seeds] == [30.0, 90.0]
    assert bench.run_info["settings"]["seeds"] == "0 1"
    assert bench.run_info["commit"] == "bbbbbb2"
    assert bench.extra_wall_s == {"evaluation": 120.0}
    assert (store / "synthetic" / "seed0_figure.png").read_bytes() == b"seed 0"  # the lowest seed's
    doc = render_pages(store, tmp_path / "docs" / "RESULTS.md")[store / "synthetic.md"]
    assert "- seed 0: AMD EPYC, 2 cores, no GPU, 1 thread(s) per run, torch 2.13.0+cpu; " in doc
    assert "commit `aaaaaa1`; started 2026-12-21T10:00:00Z" in doc
    assert "commit `bbbbbb2`; started 2026-12-22T10:00:00Z" in doc
    assert "- hardware:" not in doc


@pytest.mark.parametrize(
    ("later", "match"),
    [
        (
            session_info("bbbbbb2", "1", steps="200"),
            r"seed0 were made with other settings \(steps\)",
        ),
        (session_info("bbbbbb2", "1", precision="bf16"), "must share the precision"),
    ],
)
def test_gather_refuses_to_mix_seeds_made_otherwise(tmp_path, later, match) -> None:
    store = tmp_path / "docs" / "results" / "synthetic"
    write_experiment_seed(tmp_path / "s1" / "synthetic", 0, info=session_info("aaaaaa1", "0"))
    gather_benchmark(tmp_path / "s1" / "synthetic", store)
    before = {p.name: p.read_bytes() for p in store.iterdir()}
    write_experiment_seed(tmp_path / "s2" / "synthetic", 1, info=later)
    with pytest.raises(StoreMismatch, match=match):
        gather_benchmark(tmp_path / "s2" / "synthetic", store)
    assert {p.name: p.read_bytes() for p in store.iterdir()} == before  # left as it was


def test_gather_remakes_a_seed_it_finds_again(tmp_path) -> None:
    store = tmp_path / "docs" / "results" / "synthetic"
    write_experiment_seed(
        tmp_path / "s1" / "synthetic", 0, gap=4.0, info=session_info("aaaaaa1", "0")
    )
    gather_benchmark(tmp_path / "s1" / "synthetic", store)
    write_experiment_seed(
        tmp_path / "s2" / "synthetic", 0, gap=1.0, info=session_info("bbbbbb2", "0", steps="200")
    )
    assert gather_benchmark(tmp_path / "s2" / "synthetic", store) == 1  # nothing kept: no check
    (seed,) = load_benchmark(store).seeds
    assert seed.metrics["lam"]["informativeness"]["gap_zero_db_mean"] == 1.0
    assert seed.made["commit"] == "bbbbbb2"


def save_weights(run, step: int, value: float) -> None:
    """A checkpoint of a one-weight model in the run folder ``run`` (its digest: the run's)."""
    import torch

    from dlam.training.checkpoint import CHECKPOINTS_DIR, LATEST_FILE, save_checkpoint

    model = torch.nn.Linear(1, 1, bias=False)
    torch.nn.init.constant_(model.weight, value)
    name = f"step_{step:08d}"
    directory = run / CHECKPOINTS_DIR / name
    save_checkpoint(directory, model=model, trainer_state={}, config={}, step=step, variant="lam")
    (run / CHECKPOINTS_DIR / LATEST_FILE).write_text(name + "\n")


def test_gather_gives_each_seed_the_provenance_of_its_own_runs(tmp_path) -> None:
    """An invocation for seed 1 rewrites the experiment's run_info: seed 0, gathered again from
    the same folder, keeps its own (the store's record of the same weights, its runs being older
    than their run_info files), and a seed whose runs record theirs reads them."""
    source, store = tmp_path / "runs" / "synthetic", tmp_path / "store"
    write_experiment_seed(source, 0, info=session_info("aaaaaa1", "0"))
    save_weights(source / "seed0" / "lam", 100, 1.0)
    gather_benchmark(source, store)

    write_experiment_seed(source, 1, info=session_info("bbbbbb2", "1"))
    for run in ("lam", "compare"):
        record = session_info("ccccccc3" if run == "lam" else "bbbbbb2", "1")
        (source / "seed1" / run / "run_info.json").write_text(json.dumps(record))
    gather_benchmark(source, store)
    made = {s.seed: s.made for s in load_benchmark(store).seeds}
    assert made[0]["commit"] == "aaaaaa1"
    assert made[1]["commit"] == "ccccccc3, bbbbbb2"  # the pretraining's, then the comparison's
    assert made[1]["started"] == "2026-12-22T10:00:00Z"  # session_info's for bbbbbb2, earlier
    assert made[1]["evaluation_wall_s"] == 30.0

    save_weights(source / "seed0" / "lam", 200, 2.0)  # seed 0 trained on: other weights
    gather_benchmark(source, store)
    assert load_benchmark(store).seeds[0].made["commit"] == "bbbbbb2"  # the experiment's


def test_provenance_of_seeds_made_alike_is_theirs_not_the_latest_gathers() -> None:
    from dlam.eval.results import provenance_lines

    latest, made = session_info("bbbbbb2", "1"), session_info("aaaaaa1", "0")
    assert provenance_lines(latest, {0: made}) == [
        "- hardware: AMD EPYC, 2 cores, no GPU, 1 thread(s) per run, torch 2.13.0+cpu; "
        "commit `aaaaaa1`; started 2026-12-21T10:00:00Z"
    ]
    assert provenance_lines(latest, {0: None}) == provenance_lines(latest, {0: latest})


def test_gather_refuses_a_seed_whose_runs_ran_in_other_precisions(tmp_path) -> None:
    source = tmp_path / "runs" / "synthetic"
    write_experiment_seed(source, 0, info=session_info("aaaaaa1", "0"))
    for run, precision in (("lam", "bf16"), ("compare", "fp32")):
        record = session_info("aaaaaa1", "0", precision=precision)
        (source / "seed0" / run / "run_info.json").write_text(json.dumps(record))
    with pytest.raises(StoreMismatch, match=r"seed0: .*different precisions: \['bf16', 'fp32'\]"):
        gather_benchmark(source, tmp_path / "store")


def write_tiny_dataset(path, value: int):
    """A one-episode, one-camera dataset whose frames are all ``value``."""
    import torch

    from dlam.data import EpisodeDatasetWriter

    with EpisodeDatasetWriter(path, cameras=["c"], resolution=4, fps=10) as writer:
        writer.add_episode({"c": torch.full((3, 3, 4, 4), value, dtype=torch.uint8)}, task="t")
    return path


def test_gather_records_each_runs_data_and_refuses_seeds_of_other_data(tmp_path) -> None:
    from dlam.data import load_dataset

    store = tmp_path / "docs" / "results" / "mw"
    data = write_tiny_dataset(tmp_path / "s1" / "data", 7)
    s1 = tmp_path / "s1" / "mw"
    write_experiment_seed(s1, 0, info=session_info("aaaaaa1", "0"), data_path=data)
    gather_benchmark(s1, store)
    (seed,) = load_benchmark(store).seeds
    assert seed.runs["lam"]["data_sha256"] == load_dataset(data).content_digest()
    before = {p.name: p.read_bytes() for p in store.iterdir()}
    # a later session collected other frames: its seed may not join the table
    other = write_tiny_dataset(tmp_path / "s2" / "data", 8)
    s2 = tmp_path / "s2" / "mw"
    write_experiment_seed(s2, 1, info=session_info("bbbbbb2", "1"), data_path=other)
    with pytest.raises(StoreMismatch, match="seed0/lam read data of digest"):
        gather_benchmark(s2, store)
    assert {p.name: p.read_bytes() for p in store.iterdir()} == before
    # the same frames collected again elsewhere: the same digest, kept
    again = write_tiny_dataset(tmp_path / "s3" / "data", 7)
    s3 = tmp_path / "s3" / "mw"
    write_experiment_seed(s3, 1, info=session_info("ccccccc3", "1"), data_path=again)
    assert gather_benchmark(s3, store) == 1
    assert [s.seed for s in load_benchmark(store).seeds] == [0, 1]


def test_load_benchmark_refuses_a_foreign_folder(tmp_path) -> None:
    with pytest.raises(FileNotFoundError, match="run_info.json"):
        load_benchmark(tmp_path)


def fake_policy_results(success: dict[str, tuple[int, int]]) -> dict:
    from dlam.eval.policy_protocol import wilson_interval

    tasks = {
        t: {
            "episodes": n,
            "successes": k,
            "success_rate": k / n,
            "wilson95": list(wilson_interval(k, n)),
            "errors": [],
        }
        for t, (k, n) in success.items()
    }
    easy = [tasks[t]["success_rate"] for t in ("reach", "door-open")]
    return {
        "protocol": "alam",
        "env_preset": "alam",
        "episodes_per_task": 4,
        "max_episode_steps": 200,
        "replan_every": 5,
        "tasks": tasks,
        "tiers": {
            "easy": {"mean": statistics.fmean(easy)},
            "medium": {"mean": tasks["basketball"]["success_rate"]},
            "hard": {"mean": None},
            "very_hard": {"mean": None},
        },
        "average": statistics.fmean([statistics.fmean(easy), tasks["basketball"]["success_rate"]]),
        "task_mean": statistics.fmean(t["success_rate"] for t in tasks.values()),
    }


def test_policy_tables_tiers_and_intervals() -> None:
    from dlam.eval.results import policy_tables

    results = {
        "action_only": fake_policy_results(
            {"reach": (4, 4), "door-open": (2, 4), "basketball": (0, 4)}
        ),
        "dlam": fake_policy_results({"reach": (3, 4), "door-open": (3, 4), "basketball": (1, 4)}),
    }
    text = policy_tables({0: {"results": results, "runs": {}}}, collapsed={"dlam": "informative"})
    # action_only: easy (100 + 50) / 2 = 75, medium 0, tiers avg 37.5, task mean 50
    assert "| action_only | none | 75.0 | 0.0 | n/a | n/a | 37.5 | 50.0 |" in text
    assert "| dlam | informative | 75.0 | 25.0 | n/a | n/a | 50.0 | 58.3 |" in text
    assert "| reach | 100 [51, 100] (4/4) | 75 [30, 95] (3/4) |" in text


def test_committed_results_doc_matches_its_metrics_files(monkeypatch) -> None:
    """docs/RESULTS.md, every page of docs/results and headline.json are exactly what
    `python -m dlam.recipes.results --no-gather` renders from the committed docs/results store:
    no number in them was typed or left stale, no page is missing, and no generated page that
    the render no longer produces lingers."""
    from pathlib import Path

    from dlam.recipes.results import PAGE_MARK, render_pages, stale_pages

    root = Path(__file__).resolve().parents[2]
    if not (root / "docs" / "RESULTS.md").is_file():
        pytest.skip("no docs/RESULTS.md in this checkout")
    monkeypatch.chdir(root)
    store, doc = Path("docs/results"), Path("docs/RESULTS.md")
    files = render_pages(store, doc)
    assert doc in files and store / "headline.json" in files
    for path, text in files.items():
        assert path.is_file(), f"{path} is missing: rerun python -m dlam.recipes.results"
        assert path.read_text() == text, f"{path} is stale: rerun python -m dlam.recipes.results"
    assert stale_pages(store, files) == []
    marked = {p for p in store.glob("*.md") if p.read_text().startswith(PAGE_MARK)}
    assert marked == {p for p in files if p.suffix == ".md" and p != doc}


def test_policy_cost_rates() -> None:
    from dlam.eval.results import policy_tables

    results = {
        "dlam": fake_policy_results({"reach": (4, 4), "door-open": (2, 4), "basketball": (0, 4)})
    }
    runs = {"dlam": {"steps": 300, "batch_size": 32, "wall_s": 120.0, "eval_wall_s": 90.0}}
    text = policy_tables({0: {"results": results, "runs": runs}}, collapsed={})
    # 300 · 32 samples in 120 s = 80 /s; 12 episodes in 1.5 min = 8.0 /min
    assert "| dlam | 1 | 300 | 32 | 2.0 | 80 | 1.5 | 8.0 |" in text
    assert "threads" not in text  # no run records its threads: no column
    runs["dlam"]["threads"] = 2
    text = policy_tables({0: {"results": results, "runs": runs}}, collapsed={})
    assert "| policy | seeds | steps | batch | training threads | training (min) |" in text
    assert "| dlam | 1 | 300 | 32 | 2 | 2.0 | 80 | 1.5 | 8.0 |" in text


def test_pretraining_cost_names_each_runs_threads_else_its_sessions() -> None:
    from dlam.eval.results import Benchmark, SeedRun, cost_table

    run = {"steps": 100, "batch_size": 8, "wall_s": 200.0}
    seeds = [
        SeedRun(0, {"lam": {}}, {"lam": dict(run)}, {"threads": 1}),  # before runs recorded it
        SeedRun(1, {"lam": {}}, {"lam": {**run, "wall_s": 100.0, "threads": 2}}, {"threads": 1}),
    ]
    table = cost_table(Benchmark("b", {}, seeds))
    assert "| variant | steps | batch | threads | wall (min) | triplets/s |" in table
    # 200 s at one thread and 100 s at two: 3.3 and 1.7 min, 4.0 and 8.0 triplets/s, not averaged
    assert "| lam | 100 | 8 | 1, 2 | 3.3 at 1; 1.7 at 2 | 4.0 at 1; 8.0 at 2 |" in table
    seeds.append(SeedRun(2, {"lam": {}}, {"lam": {**run, "wall_s": 400.0}}, {"threads": 1}))
    # seeds 0 and 2 at one thread: 200 s and 400 s, 5.0 ± 2.4 min, 3.0 ± 1.4 triplets/s
    assert "| lam | 100 | 8 | 1, 2 | 5.0 ± 2.4 at 1; 1.7 at 2 | 3.0 ± 1.4 at 1; 8.0 at 2 |" in (
        cost_table(Benchmark("b", {}, seeds))
    )
    assert "threads" not in cost_table(Benchmark("b", {}, seeds[:1]))
    # a seed of an older store knows no thread count: its part reads n/a (200 s, 3.3 min; seed 2
    # alone at one thread, 400 s, 6.7 min)
    seeds[0] = SeedRun(0, {"lam": {}}, {"lam": dict(run)}, {})
    assert "| 3.3 at n/a; 1.7 at 2; 6.7 at 1 |" in cost_table(Benchmark("b", {}, seeds))


def test_policy_tables_libero_suites() -> None:
    """The Table 2 layout from what evaluate_libero writes: suite means, n/a for suites that
    were not evaluated, their average, and the trials in the protocol line."""
    from dlam.eval.libero_protocol import summarize_libero_results
    from dlam.eval.policy_protocol import TaskResult
    from dlam.eval.results import policy_tables

    def results(successes: dict[str, list[bool]]) -> dict:
        summary = summarize_libero_results(
            {"libero_object": [TaskResult(task, outcomes) for task, outcomes in successes.items()]}
        )
        limits = {"libero_object": 280}
        return {
            "benchmark": "libero",
            "protocol": "openpi",
            "env_preset": "openpi",
            "trials_per_task": 3,
            "init_states": [0, 1, 2],
            "max_episode_steps": limits,
            "num_steps_wait": 10,
            "replan_every": 5,
            **summary,
        }

    policies = {
        "action_only": results(
            {"libero_object/0": [True, False, False], "libero_object/1": [False, False, False]}
        ),
        "lam": results(
            {"libero_object/0": [True, True, False], "libero_object/1": [True, False, False]}
        ),
    }
    text = policy_tables({0: {"results": policies, "runs": {}}}, collapsed={"lam": "informative"})
    assert "| policy | encoder latent | Spatial | Object | Goal | Long | Avg | task mean |" in text
    # action_only: object (1/3 + 0) / 2 = 16.7; lam: (2/3 + 1/3) / 2 = 50
    assert "| action_only | none | n/a | 16.7 | n/a | n/a | 16.7 | 16.7 |" in text
    assert "| lam | informative | n/a | 50.0 | n/a | n/a | 50.0 | 50.0 |" in text
    assert "3 trials per task from init states 0-2, at most libero_object 280 steps" in text
    assert "| libero_object/0 | 33 [6, 79] (1/3) | 67 [21, 94] (2/3) |" in text


def test_gather_policies_reads_training_facts_from_the_named_checkpoint(tmp_path) -> None:
    """A re-evaluation folder holds only evaluations; the steps, batch and training time come
    from the run whose checkpoint its results.json names."""
    from dlam.recipes.results import gather_policies

    trained = tmp_path / "trained" / "seed0" / "dlam"
    (trained / ".hydra").mkdir(parents=True)
    (trained / ".hydra" / "config.yaml").write_text("trainer:\n  steps: 300\n  batch_size: 32\n")
    (trained / "wall_s").write_text("120\n")
    source = tmp_path / "mt50"
    evaluation = source / "seed0" / "dlam" / "eval"
    evaluation.mkdir(parents=True)
    (source / "run_info.json").write_text("{}")
    result = fake_policy_results({"reach": (1, 2), "door-open": (0, 2), "basketball": (0, 2)})
    result["checkpoint"] = str(trained / "checkpoints" / "step_00000300")
    (evaluation / "results.json").write_text(json.dumps(result))
    (evaluation / "wall_s").write_text("90\n")
    # trained at one commit and evaluated at another (the experiment's run_info names neither)
    (trained / "run_info.json").write_text(json.dumps(session_info("aaaaaa1", "0")))
    (evaluation / "run_info.json").write_text(json.dumps(session_info("bbbbbb2", "0")))

    assert gather_policies(source, tmp_path / "store") == 1
    stored = json.loads((tmp_path / "store" / "seed0.json").read_text())
    made = stored["runs"]["dlam"].pop("made")
    assert stored["runs"]["dlam"] == {
        "steps": 300,
        "batch_size": 32,
        "wall_s": 120.0,
        "eval_wall_s": 90.0,
    }
    assert made["commit"] == "aaaaaa1, bbbbbb2"
    assert made["started"] == "2026-12-21T10:00:00Z"  # the training's, the earlier
    assert made["precision"] == {"precision": "fp32"}
    assert stored["results"]["dlam"]["tasks"]["reach"]["successes"] == 1


def test_gather_policies_keeps_the_seeds_an_earlier_session_evaluated(tmp_path) -> None:
    from dlam.recipes.results import gather_policies

    def session(name: str, seed: int, successes: int, commit: str, steps: str = "300"):
        source = tmp_path / name / "mt10"
        evaluation = source / f"seed{seed}" / "action_only" / "eval"
        evaluation.mkdir(parents=True)
        (source / "run_info.json").write_text(
            json.dumps(session_info(commit, str(seed), steps=steps))
        )
        result = fake_policy_results(
            {"reach": (successes, 4), "door-open": (0, 4), "basketball": (0, 4)}
        )
        result["checkpoint"] = str(tmp_path / name / "trained")
        result["data"] = {"path": "data", "sha256": "same"}
        (evaluation / "results.json").write_text(json.dumps(result))
        return source

    store = tmp_path / "store"
    assert gather_policies(session("s1", 0, 1, "aaaaaa1"), store) == 1
    assert gather_policies(session("s2", 1, 3, "bbbbbb2"), store) == 1
    stored = {p.stem: json.loads(p.read_text()) for p in store.glob("seed*.json")}
    reach = {s: stored[s]["results"]["action_only"]["tasks"]["reach"]["successes"] for s in stored}
    assert reach == {"seed0": 1, "seed1": 3}
    assert {s: stored[s]["runs"]["action_only"]["made"]["commit"] for s in stored} == {
        "seed0": "aaaaaa1",
        "seed1": "bbbbbb2",
    }
    assert json.loads((store / "run_info.json").read_text())["settings"]["seeds"] == "0 1"
    with pytest.raises(StoreMismatch, match="other settings"):
        gather_policies(session("s3", 2, 0, "ccccccc3", steps="600"), store)


def policy_session(
    root, commit: str, made: dict[tuple[int, str], int], *, data: str = "d1", weights=None
):
    """A policy experiment's folder as one session leaves it: ``made`` gives each
    ``(seed, policy)`` evaluated and its reach successes out of 4; every policy read the data of
    digest ``data``; ``weights`` gives a latent policy's encoder digest (default ``w-<policy>``)."""
    weights = weights or {}
    source = root / commit / "mt10"
    seeds = " ".join(sorted({str(seed) for seed, _ in made}))
    info = session_info(commit, seeds)
    info["settings"] = {"seed": seeds, "policies": "action_only lam alam", "steps": "300"}
    source.mkdir(parents=True)
    (source / "run_info.json").write_text(json.dumps(info))
    for (seed, policy), successes in made.items():
        evaluation = source / f"seed{seed}" / policy / "eval"
        evaluation.mkdir(parents=True)
        result = fake_policy_results(
            {"reach": (successes, 4), "door-open": (0, 4), "basketball": (0, 4)}
        )
        result["checkpoint"] = str(root / commit / "trained" / f"seed{seed}" / policy)
        result["data"] = {"path": "runs/mt10/data", "sha256": data}
        result["encoder"] = None
        if policy != "action_only":
            path = f"runs/encoders/seed0/{policy}"
            result["encoder"] = {"path": path, "sha256": weights.get(policy, f"w-{policy}")}
        (evaluation / "results.json").write_text(json.dumps(result))
    return source


def test_gather_policies_keeps_the_policies_an_earlier_session_made(tmp_path) -> None:
    """Sessions make some policies of a seed each: the store holds the union, in the
    experiment's policy order, each policy with its own session's provenance."""
    from dlam.recipes.results import gather_policies

    store = tmp_path / "store"
    first = {(0, "action_only"): 1, (0, "lam"): 2}
    assert gather_policies(policy_session(tmp_path, "aaaaaa1", first), store) == 1
    later = {(0, "alam"): 3, (1, "lam"): 4, (0, "lam"): 0}
    assert gather_policies(policy_session(tmp_path, "bbbbbb2", later), store) == 2
    stored = {p.stem: json.loads(p.read_text()) for p in store.glob("seed*.json")}
    assert list(stored["seed0"]["results"]) == ["action_only", "lam", "alam"]
    assert list(stored["seed1"]["results"]) == ["lam"]
    reach = {
        (s, p): r["tasks"]["reach"]["successes"]
        for s, payload in stored.items()
        for p, r in payload["results"].items()
    }
    # seed0/lam was remade by the later session: its result replaces the earlier one
    assert reach == {
        ("seed0", "action_only"): 1,
        ("seed0", "lam"): 0,
        ("seed0", "alam"): 3,
        ("seed1", "lam"): 4,
    }
    commits = {(s, p): f["made"]["commit"] for s, x in stored.items() for p, f in x["runs"].items()}
    assert commits == {
        ("seed0", "action_only"): "aaaaaa1",
        ("seed0", "lam"): "bbbbbb2",
        ("seed0", "alam"): "bbbbbb2",
        ("seed1", "lam"): "bbbbbb2",
    }
    assert json.loads((store / "run_info.json").read_text())["settings"]["seed"] == "0 1"


@pytest.mark.parametrize(
    "later, match",
    [
        ({"data": "d2"}, "trained on data"),
        ({"weights": {"lam": "w-other"}}, "same model"),
        ({"weights": {"lam": None}}, "same model"),
    ],
)
def test_gather_policies_refuses_policies_of_other_data_or_encoders(tmp_path, later, match):
    from dlam.recipes.results import gather_policies

    store = tmp_path / "store"
    gather_policies(policy_session(tmp_path, "aaaaaa1", {(0, "lam"): 1}), store)
    before = {p.name: p.read_bytes() for p in store.iterdir()}
    with pytest.raises(StoreMismatch, match=match):
        gather_policies(policy_session(tmp_path, "bbbbbb2", {(1, "lam"): 2}, **later), store)
    assert {p.name: p.read_bytes() for p in store.iterdir()} == before


def test_gather_policies_accepts_another_encoder_path_with_other_weights(tmp_path) -> None:
    """Only an encoder of the same path must have the same weights: alam's encoder is not lam's."""
    from dlam.recipes.results import gather_policies

    store = tmp_path / "store"
    gather_policies(policy_session(tmp_path, "aaaaaa1", {(0, "lam"): 1}), store)
    assert gather_policies(policy_session(tmp_path, "bbbbbb2", {(0, "alam"): 2}), store) == 1


def test_policy_page_names_each_policys_session_and_fills_missing_seeds(tmp_path) -> None:
    from dlam.recipes.results import _policy_section, gather_policies

    store = tmp_path / "store"
    gather_policies(policy_session(tmp_path, "aaaaaa1", {(0, "action_only"): 1}), store)
    gather_policies(policy_session(tmp_path, "bbbbbb2", {(0, "lam"): 2, (1, "lam"): 3}), store)
    text = _policy_section(store, {}, "MT10", "two sessions")
    assert "- seed 0, action_only: AMD EPYC" in text and "commit `aaaaaa1`" in text
    assert "- seed 0, lam: AMD EPYC" in text and "- seed 1: AMD EPYC" in text
    # task means: action_only 1/12 in seed 0 only; lam 2/12 and 3/12
    assert "| action_only | 8.3 | n/a | 8.3 |" in text
    assert "| lam | 16.7 | 25.0 | 20.8 ± 5.9 |" in text
    assert "Cost per run over the seeds" in text


def test_gap_by_span_shows_the_gap_and_the_zero_z_psnr_per_span() -> None:
    rendered = render_benchmark(two_seed_benchmark(), title="t", description="d")
    # dlam, span 1: gaps 3.5 - 0.5 and 2.5 - 0.5 dB, z = 0 PSNR 22 - 3 and 23 - 2 dB; span 2:
    # gaps 3.5 and 2.5 dB, z = 0 PSNR 22 - 3.5 and 23 - 2.5 dB
    assert "| dlam | +2.50 ± 0.71 (20.00 ± 1.41) | +3.00 ± 0.71 (19.50 ± 1.41) |" in rendered
    # alam, span 4: gap 4.5 dB in both seeds, z = 0 PSNR 21 - 4.5
    assert "| +4.50 ± 0.00 (16.50 ± 0.00) |" in rendered


def test_bench_printouts_render_one_subsection_per_cpu_kind(tmp_path) -> None:
    """gather_bench keeps each CPU kind's printouts apart, and the section names each kind as the
    bench experiment's cpu_kinds do."""
    from dlam.recipes.results import gather_bench

    source, store = tmp_path / "runs", tmp_path / "store"
    printouts = {
        (
            "avx2",
            "late_fusion_b32",
        ): "python -m dlam.bench pretrain-step\nprecision=fp32\nmfu=0.700",
        ("amx", "b32"): "python -m dlam.bench pretrain-step\nmfu=0.225",
    }
    for (kind, name), text in printouts.items():
        (source / kind).mkdir(parents=True, exist_ok=True)
        (source / kind / f"{name}.txt").write_text(text + "\n")
    assert gather_bench(source, store / "bench") == 2
    page = render_pages(store, tmp_path / "RESULTS.md")[store / "bench.md"]
    section = page.split("## Throughput")[1]
    headings = ("Intel Xeon with AMX", "AMD EPYC with AVX2 only")
    amx, avx2 = (section.index(f"### {heading}\n") for heading in headings)
    assert amx < section.index("mfu=0.225") < avx2 < section.index("mfu=0.700")
    assert "```text\nprecision=fp32\nmfu=0.700\n```" in section


def test_printouts_section_shows_each_file_under_the_title(tmp_path) -> None:
    from dlam.experiments import Experiment
    from dlam.experiments.spec import RunSpec

    store = tmp_path / "store"
    (store / "experts").mkdir(parents=True)
    (store / "experts" / "b.txt").write_text("python -m x --b\nline b\n")
    (store / "experts" / "a.txt").write_text("python -m x --a\nline a1\nline a2\n")
    experts = Experiment(
        name="experts",
        kind="printouts",
        title="Scripted experts",
        description="Prose.",
        run=RunSpec(output="runs/experts"),
    )
    text = render_pages(store, tmp_path / "RESULTS.md", (experts,))[store / "experts.md"]
    section = text[text.index("## Scripted experts") :]
    assert section == (
        "## Scripted experts\n\nProse.\n\n"
        "`python -m x --a`\n\n```text\nline a1\nline a2\n```\n\n"
        "`python -m x --b`\n\n```text\nline b\n```\n"
    )


# --- σ and ρ: moved from their initial values? ---------------------------------------------------
def test_variance_moved_reads_the_log_variance_spread_where_measured_else_the_dims_spread() -> None:
    from dlam.eval.results import variance_moved

    still = {"sigma_mean": 1.01, "sigma_std_across_dims": 0.02}
    assert variance_moved(still) is False
    assert variance_moved({**still, "sigma_mean": 0.94}) is True  # |0.94 - 1| ≥ 0.05
    assert variance_moved({**still, "sigma_std_across_dims": 0.06}) is True  # spread ≥ 0.05
    # the spread of ℓ over transitions, where measured, decides instead of the dims spread
    assert variance_moved({**still, "log_var_std_across_transitions": 0.05}) is False
    assert variance_moved({**still, "log_var_std_across_transitions": 0.2}) is True
    dims = {"sigma_mean": 1.0, "sigma_std_across_dims": 0.2, "log_var_std_across_transitions": 0.05}
    assert variance_moved(dims) is False
    # not measured: a point variant, or no spread at all
    assert variance_moved({"sigma_mean": None, "sigma_std_across_dims": None}) is None
    assert variance_moved({"sigma_mean": 1.0}) is None


def test_rho_moved_is_its_magnitude_against_the_tolerance() -> None:
    from dlam.eval.results import rho_moved

    assert rho_moved({"rho": 0.0}) is False
    assert rho_moved({"rho": -0.049}) is False
    assert rho_moved({"rho": -0.05}) is True
    assert rho_moved({"rho": 0.3}) is True
    assert rho_moved({"rho": None}) is None
    assert rho_moved({}) is None


def _ablation_benchmark(*, sigma: float, rho: float) -> Benchmark:
    """Two seeds of the four ablation rows; full DLAM's cumulative PSNR 21 / 23 dB against 20 dB,
    its σ (mean ``sigma``, dims spread 0.01) and ρ as given."""
    seeds = []
    for seed, full_psnr in ((0, 21.0), (1, 23.0)):
        metrics = {
            v: fake_metrics(
                r_comp=[0.5] * 4, r_rev=[1.0] * 4, psnr=[20.0] * 4, gap=4.0, collapsed=False
            )
            for v in ABLATION_VARIANTS
        }
        metrics["dlam"] = fake_metrics(
            r_comp=[0.5] * 4, r_rev=[1.0] * 4, psnr=[full_psnr] * 4, gap=4.0, collapsed=False
        )
        metrics["dlam"]["variance"] = {"sigma": {"mean": sigma, "std_across_dims": 0.01}}
        metrics["dlam"]["model"] = {"rho": rho}
        seeds.append(SeedRun(seed, metrics))
    return Benchmark("abl", {}, seeds)


def test_claims_about_unmoved_variance_or_rho_are_not_testable_here() -> None:
    from dlam.eval.results import claims, moved

    psnr = "Ablation (3k–5k): full DLAM beats {} on cumulative PSNR"
    still = _ablation_benchmark(sigma=1.0, rho=0.001)
    assert moved(still) == {"variance": False, "rho": False}
    by_claim = {c.claim: c for c in claims(still)}
    for other in ("dlam_mean_only", "dlam_rho0"):
        claim = by_claim[psnr.format(other)]
        assert claim.verdict == "not testable here"
        assert claim.text.endswith("measured holds: Δ = +2.000 ± 1.414; better in 2/2 seeds")
        assert (claim.seeds_better, claim.seeds) == (2, 2)
    assert by_claim[psnr.format("dlam_mean_only")].text.startswith(
        "not testable here: σ did not move from 1"
    )
    # relations against no relations concern neither σ nor ρ
    assert by_claim[psnr.format("dlam_no_relations")].verdict == "holds"
    # ρ moved (σ not): only the mean-only claims stay untestable
    rho = {c.claim: c for c in claims(_ablation_benchmark(sigma=1.0, rho=0.2))}
    assert rho[psnr.format("dlam_rho0")].verdict == "holds"
    assert rho[psnr.format("dlam_mean_only")].verdict == "not testable here"
    sigma = {c.claim: c for c in claims(_ablation_benchmark(sigma=0.7, rho=0.001))}
    assert sigma[psnr.format("dlam_mean_only")].verdict == "holds"
    # the rendered page names the rule and marks the rows
    page = render_benchmark(still, title="t", description="d")
    assert NOT_MOVED_RULE in page
    assert f"| {psnr.format('dlam_rho0')} | not testable here: ρ did not move from 0;" in page


def test_tables_show_sigma_rho_and_the_own_operator_residual() -> None:
    bench = _ablation_benchmark(sigma=1.0, rho=0.001)
    for s in bench.seeds:
        s.metrics["dlam"]["bands"]["3k-5k"]["r_comp_operator"] = 0.25
    page = render_benchmark(bench, title="t", description="d")
    assert "| R_comp 3k-5k, own operator | mean σ | ρ |" in page
    # dlam's row of the relations table ends with the operator residual, σ and ρ
    assert "| 0.250 ± 0.000 | 1.000 ± 0.000 | +0.0010 ± 0.0000 |" in page
    # unmeasured: the other variants have no variance report, ρ or operator residual
    assert "| dlam_rho0 | n/a (not measured) | n/a (not measured) |" in page
    assert (
        "| dlam | 1.000 ± 0.000 | n/a (not measured) | n/a (not measured) | 0.010 ± 0.000 |" in page
    )


# --- the document and its pages -------------------------------------------------------------------
def _store_with_two_benchmarks(root) -> tuple:
    """A store with benchmarks ``a`` (two seeds) and ``b``, and their experiments."""
    from dlam.experiments import Experiment

    store = root / "docs" / "results"
    for name, bench in (("a", two_seed_benchmark()), ("b", two_seed_benchmark(collapsed=True))):
        folder = store / name
        folder.mkdir(parents=True)
        (folder / "run_info.json").write_text(json.dumps({"commit": "abc", "started": name}))
        for seed in bench.seeds:
            payload = {"metrics": seed.metrics, "runs": {}}
            (folder / f"seed{seed.seed}.json").write_text(json.dumps(payload))
        (folder / "psnr_vs_span.png").write_bytes(b"png")
    experiments = tuple(
        Experiment(
            name=n,
            kind="pretrain",
            title=f"Title {n}",
            description=f"About {n}.",
            comparison=True,
            made_by="x",
        )
        for n in ("a", "b")
    )
    return store, experiments


def test_pages_one_per_experiment_and_a_shared_page(tmp_path) -> None:
    from dlam.eval.results import Page
    from dlam.experiments import Document
    from dlam.recipes.results import PAGE_MARK, render_pages

    store, experiments = _store_with_two_benchmarks(tmp_path)
    doc = tmp_path / "docs" / "RESULTS.md"
    document = Document(title="R", intro="Intro.", order=("a", "b"))
    shared = (Page("appendix", "Appendix", "The probes.", ("b",)),)
    files = render_pages(store, doc, experiments, document, shared)
    assert list(files) == [doc, store / "a.md", store / "appendix.md", store / "headline.json"]
    own, appendix = files[store / "a.md"], files[store / "appendix.md"]
    assert own.startswith(f"{PAGE_MARK}\n[← R](../RESULTS.md)\n\n## Title a\n\nAbout a.\n")
    assert "![psnr_vs_span](a/psnr_vs_span.png)" in own  # figures relative to the page
    assert appendix.startswith(f"{PAGE_MARK}\n[← R](../RESULTS.md)\n\n# Appendix\n\nThe probes.")
    assert "## Title b" in appendix
    index = files[doc]
    assert "## Title a" not in index
    assert "- [Title a](results/a.md)\n- [Appendix](results/appendix.md)\n  - Title b" in index
    # the headline: a row for a (its own page), a line for the appendix, no row for b
    assert "| [a](results/a.md) | used in 2 of 2 seeds: alam, dlam |" in index
    assert "1 more pretraining experiment: [appendix](results/appendix.md)." in index
    assert index.index("## Headline") < index.index("## Contents")
    headline = json.loads(files[store / "headline.json"])
    assert headline["pretrain"]["b"]["page"] == "appendix.md"
    assert headline["pretrain"]["b"]["claims"] is None  # every latent collapsed: none checked


def test_main_writes_the_pages_and_removes_a_stale_one(tmp_path, monkeypatch) -> None:
    from dlam.recipes import results

    store, experiments = _store_with_two_benchmarks(tmp_path)
    (store / "gone.md").write_text(results.PAGE_MARK + "\nan old page\n")
    (store / "notes.md").write_text("## Notes\n\nHand-written.\n")
    monkeypatch.setattr(results, "load_experiments", lambda: experiments)
    monkeypatch.chdir(tmp_path)
    results.main(["--no-gather"])
    assert not (store / "gone.md").exists()
    assert (store / "notes.md").read_text() == "## Notes\n\nHand-written.\n"  # not generated
    assert {p.name for p in store.glob("*.md")} == {"a.md", "b.md", "notes.md"}
    assert (tmp_path / "docs" / "RESULTS.md").read_text().rstrip().endswith("Hand-written.")


def test_headline_section_counts_claims_by_verdict_with_their_seeds() -> None:
    from dlam.eval.headline import render_headline

    def claim(verdict: str, better: int) -> dict:
        return {"claim": "c", "verdict": verdict, "seeds_better": better, "seeds": 3}

    variant = {"collapsed_seeds": 0, "variance_moved": False, "rho_moved": False}
    headline = {
        "pretrain": {
            "x": {
                "page": "x.md",
                "seeds": [0, 1, 2],
                "variants": {"lam": variant, "dlam": {**variant, "collapsed_seeds": 2}},
                "claims": [
                    claim("holds", 3),
                    claim("holds", 3),
                    claim("holds", 2),
                    claim("fails", 0),
                    claim("not testable here", 3),
                ],
            },
            "y": {"page": "appendix.md", "seeds": [0], "variants": {}, "claims": None},
        },
        "transfer": {
            "t": {
                "page": "t.md",
                "seeds": [0, 1],
                "render_matched": True,
                "demos_per_task": 20,
                "episodes_per_task": 20,
                "policies": {"action_only": {"success": 0.585, "success_per_seed": [0.59, 0.58]}},
            }
        },
    }
    text = render_headline(headline, link=lambda page: f"results/{page}")
    latent = "used in 3 of 3 seeds: lam; collapsed in 2 of 3 seeds: dlam"
    verdicts = (
        "holds: 3 (2 in 3 of 3 seeds, 1 in 2 of 3 seeds); fails: 1 (in 0 of 3 seeds); "
        "not testable here: 1"
    )
    assert f"| [x](results/x.md) | {latent} | no / no | {verdicts} |" in text
    assert "1 more pretraining experiment: [appendix](results/appendix.md)." in text
    policy = "action_only 58.5 % (seeds 0, 1: 59.0 %, 58.0 %)"
    assert f"| [t](results/t.md) | yes | 20 | 20 | {policy} |" in text
    assert len(text.splitlines()) <= 40
    assert render_headline({"pretrain": {}, "transfer": {}}, link=str) == ""


def test_variance_table_ranks_sigma_against_a_known_level_only_where_measured() -> None:
    bench = two_seed_benchmark()
    assert "Spearman" not in variance_table(bench)
    for seed, value in zip(bench.seeds, (0.25, 0.75), strict=True):
        seed.metrics["dlam"]["variance"] = {
            "sigma": {"mean": 1.0},
            "true_uncertainty_spearman": value,
            "sigma_displacement_spearman": -value,
        }
    table = variance_table(bench).splitlines()
    assert table[0].endswith("| Spearman(σ, known level) | Spearman(σ, displacement) |")
    dlam = next(row for row in table if row.startswith("| dlam |"))
    # mean ± sample std over the two seeds: 0.5 ± 0.354
    assert dlam.endswith("| +0.500 ± 0.354 | -0.500 ± 0.354 |")
    alam = next(row for row in table if row.startswith("| alam |"))
    assert alam.endswith("| n/a (not measured) | n/a (not measured) |")


def test_former_results_doc_path_names_the_package_objects() -> None:
    import dlam.eval.results as results
    import dlam.eval.results_doc as former

    assert former.__all__ == results.__all__
    assert all(getattr(former, name) is getattr(results, name) for name in results.__all__)


def test_a_run_whose_wall_time_is_unknown_is_named_and_left_out_of_the_totals(tmp_path) -> None:
    source = tmp_path / "runs" / "synthetic"
    write_experiment_seed(source, 0)
    run = source / "seed0" / "lam"
    (run / "wall_s").unlink()  # the runner's files after a launch ended unseen
    (run / "wall_s_unknown").touch()
    (run / "wall_s_parts").write_text("120\n")
    store = tmp_path / "docs" / "results"
    gather_benchmark(source, store / "synthetic")
    assert load_benchmark(store / "synthetic").seeds[0].runs["lam"]["wall_s_at_least"] == 120.0
    doc = render_pages(store, tmp_path / "docs" / "RESULTS.md")[store / "synthetic.md"]
    # only the evaluation's 30 s are known: 0.5 min
    assert (
        "wall time: 0.5 min in all (of which evaluation 0.5 min), without the training of lam of "
        "seed 0 (wall time unknown)"
    ) in doc
    assert "| lam | 100 |" not in doc.split("### Cost")[1]
    assert "not in the table: lam (seed 0, at least 2.0 min)." in doc


def test_a_pretrain_experiments_printouts_follow_its_section(tmp_path) -> None:
    from dlam.recipes.results import gather_printouts

    source = tmp_path / "runs" / "synthetic"
    write_experiment_seed(source, 0)
    (source / "compare_other_view.txt").write_text(
        "python -m dlam.recipes.compare x=1\nlam: +3 dB\n"
    )
    store = tmp_path / "docs" / "results"
    gather_benchmark(source, store / "synthetic")
    assert gather_printouts(source, store / "synthetic") == 1
    doc = render_pages(store, tmp_path / "docs" / "RESULTS.md")[store / "synthetic.md"]
    printouts = doc.split("### Printouts\n\n")[1]
    assert printouts.startswith("`python -m dlam.recipes.compare x=1`\n\n```text\nlam: +3 dB\n```")


def test_a_policy_experiments_printouts_follow_its_section_and_outlive_its_run_folder(
    tmp_path,
) -> None:
    from dlam.experiments import Experiment
    from dlam.recipes.results import _sections, gather_policies, gather_printouts

    store = tmp_path / "store" / "mt10"
    source = policy_session(tmp_path, "aaaaaa1", {(0, "lam"): 1})
    (source / "label_probe.txt").write_text("python -m dlam.eval.label_probe x\nR² 0.5\n")
    gather_policies(source, store)
    assert gather_printouts(source, store) == 1
    later = policy_session(tmp_path, "bbbbbb2", {(1, "lam"): 2})  # no printout in its folder
    gather_policies(later, store)
    assert gather_printouts(later, store) == 0
    experiment = Experiment(name="mt10", kind="policy", title="T", description="D", source="mt10")
    section = _sections(store.parent, (experiment,))["mt10"]
    printouts = section.split("### Printouts\n\n")[1]
    assert printouts == "`python -m dlam.eval.label_probe x`\n\n```text\nR² 0.5\n```"


def test_policy_page_counts_collapsed_encoders_over_the_policys_own_seeds(tmp_path) -> None:
    """Policy seed s is labelled by encoder seed s: an encoder seed without that policy (seed 2
    here, trained before its policies) does not count, a policy seed without its encoder says so."""
    from dlam.recipes.results import _policy_section, gather_policies

    store = tmp_path / "store"
    made = {(0, "action_only"): 1, (0, "lam"): 2, (1, "lam"): 3, (0, "alam"): 1, (1, "alam"): 0}
    gather_policies(policy_session(tmp_path, "aaaaaa1", made), store)
    collapsed = {"lam": {0: False, 1: True, 2: True}, "alam": {0: True}}
    text = _policy_section(store, collapsed, "MT10", "encoders")
    assert "| lam | collapsed in 1/2 seeds |" in text
    assert "| alam | collapsed in 1/1 seeds (1 not in the encoder benchmark) |" in text
    assert "| action_only | none |" in text
