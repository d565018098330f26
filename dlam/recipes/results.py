"""Regenerate ``docs/RESULTS.md`` from metrics files.

Two steps, both run by default::

    python -m dlam.recipes.results                 # gather runs/results into docs/results, render
    python -m dlam.recipes.results --no-gather     # render from the committed store only

*Gather* reads the experiment folders that ``scripts/results/*.sh`` write
(``runs/results/<bench>/``: ``run_info.json``, ``seed<s>/<variant>/`` pretraining runs,
``seed<s>/compare/comparison.json``; policies: ``seed<s>/<policy>/eval/results.json``) and writes
the compact store that is committed (``docs/results/<bench>/``: ``run_info.json``,
``seed<s>.json``, the first seed's figures). *Render* builds the document from the store alone,
so the committed doc can be regenerated without rerunning anything. No number in the document is
typed: the prose of ``docs/results/notes.md`` is included verbatim and carries none.
"""

from __future__ import annotations

import argparse
import csv
import json
import shutil
from pathlib import Path
from typing import Any

from omegaconf import OmegaConf

from dlam.eval.results_doc import load_benchmark, policy_tables, render_benchmark
from dlam.training.checkpoint import CHECKPOINTS_DIR

__all__ = [
    "BENCHMARKS",
    "POLICY_BENCHMARKS",
    "gather_bench",
    "gather_benchmark",
    "gather_policies",
    "main",
    "render_document",
]

#: The candidate protocol's environment for scripts/results/metaworld.sh (issue 7): the noisy
#: wrist-camera data and its pretraining departures, and the same with a fifth of the paper's
#: relation weights.
_NOISY_DATA_ENV = "NOISE=0.5 DATA=runs/results/metaworld_gripper_noisy/data"
_NOISY_NORM_EXTRA = "model.scale_invariant_relations=true model_size.decoder_latent_norm=true"
_NOISY_NORM_ENV = f'{_NOISY_DATA_ENV} EXTRA="{_NOISY_NORM_EXTRA}"'
_REL001_ENV = (
    f'{_NOISY_DATA_ENV} EXTRA="{_NOISY_NORM_EXTRA} model.comp_coef=0.01 model.rev_coef=0.01"'
)


def _rel001_links(variants_by_seed: dict[int, tuple[str, ...]]) -> str:
    """The ``REUSE`` links of scripts/results/metaworld.sh to the runs in the rel001 section's
    folder, ``{seed: variants}`` in the script's seed-then-variant order."""
    return " ".join(
        f"seed{s}/{v}=runs/results/metaworld_gripper_noisy_norm_3000_rel001/seed{s}/{v}"
        for s, variants in variants_by_seed.items()
        for v in variants
    )


#: The variants with relation terms, in the scripts' order.
_RELATION_VARIANTS = ("alam", "dlam_mean_only", "dlam_rho0", "dlam")

#: ``{folder: (title, description, show the paper-style comparison)}``, in document order.
BENCHMARKS: dict[str, tuple[str, str, bool]] = {
    "synthetic": (
        "Synthetic benchmark: panning video with a known displacement",
        "A camera pans over a random texture with a per-episode velocity "
        "(`dlam.data.make_translation_video`), so every transition has a ground-truth "
        "displacement that composes additively and reverses by negation. Made by "
        "`scripts/results/synthetic.sh`; held-out windows come from a video of another seed.",
        True,
    ),
    "protocol": (
        "Protocol ablation: why the encoder fuses the two frames early",
        "The same synthetic runs (seed 0) against the same variants with the paper-style late "
        "fusion (each frame tokenized and encoded, queries attend over both), same budget. Made by "
        "`scripts/results/protocol.sh`.",
        False,
    ),
    "metaworld": (
        "MetaWorld MT50 scripted-expert video",
        "All 50 MT50 tasks, scripted experts, corner2 camera, 64 px, frame gap k = 10; held-out "
        "windows come from held-out episodes. Made by `scripts/results/metaworld.sh`.",
        True,
    ),
    "metaworld_gripper": (
        "MetaWorld with the wrist camera (gripperPOV): a protocol probe",
        "The same data recipe (tasks, episodes, gap) as the MetaWorld benchmark, filmed by the "
        "camera on the gripper, so that the arm's motion moves the whole frame (as the pan does "
        "in the synthetic benchmark). It was trained for more steps than the corner2 runs (see "
        "below), so camera and budget are confounded. Made by `CAMERA=gripperPOV "
        "STEPS=1500 OUT=runs/results/metaworld_gripper "
        "scripts/results/metaworld.sh`.",
        True,
    ),
    "libero": (
        "LIBERO-Object scripted-expert video",
        "All 10 LIBERO-Object tasks, the pick-and-place expert's rollouts from fixed init "
        "states (three per task, all successful), agent-view camera, 64 px, frame gap k = 10, "
        "the paper's presets; held-out windows come from held-out episodes. Two variants "
        '(lam, dlam) for the budget of one session. Made by `VARIANTS="lam dlam" '
        "scripts/results/libero.sh`.",
        True,
    ),
    "libero_policy": (
        "LIBERO-Object demonstrations from sampled placements",
        "The demonstrations of the LIBERO policy transfer below: the pick-and-place expert on "
        "all 10 LIBERO-Object tasks, ten episodes per task, each from a placement LIBERO "
        "samples with the episode's seed (not one of the 50 evaluation init states), agent "
        "view at 64 px rendered as the openpi evaluation renders (256 px, shadows and "
        "reflections); frame gap k = 10, the paper's presets, held-out episodes. lam and dlam "
        "are pretrained on its video and their frozen encoders label the policies' latent "
        "targets. Made by `scripts/results/libero_policy.sh`.",
        True,
    ),
    "synthetic_scale_invariant": (
        "Departure probe: scale-invariant relation losses on the synthetic benchmark",
        "`model.scale_invariant_relations=true` (a departure from the paper, off in the presets): "
        "the composition and reversal losses measure their mean error relative to the size of "
        "the means, so that shrinking the latent towards 0 no longer satisfies them. The "
        "variants with relation terms that the issue-7 acceptance names (alam, dlam), seed 0, "
        "otherwise the synthetic benchmark's exact protocol and budget; compare with seed 0 of "
        'the synthetic tables. Made by `VARIANTS="alam dlam" SEEDS=0 '
        "EXTRA=model.scale_invariant_relations=true OUT=runs/results/synthetic_scale_invariant "
        "scripts/results/synthetic.sh`.",
        True,
    ),
    "metaworld_gripper_si": (
        "Departure probe: scale-invariant relation losses on MetaWorld with the wrist camera",
        "The wrist-camera probe's data, budget and seed with `model.scale_invariant_relations="
        "true`. Only variants with relation terms change under the switch, so lam and "
        "dlam_no_relations are the wrist-camera probe's own runs (linked, not retrained); "
        "alam, dlam_mean_only, dlam_rho0 and dlam are retrained with it. Made by "
        "`CAMERA=gripperPOV STEPS=1500 DATA=runs/results/metaworld_gripper/data "
        "OUT=runs/results/metaworld_gripper_si EXTRA=model.scale_invariant_relations=true "
        "scripts/results/metaworld.sh` (with lam and dlam_no_relations linked from "
        "runs/results/metaworld_gripper/seed0).",
        True,
    ),
    "metaworld_gripper_probes": (
        "Wrist-camera protocol probes: budget, source masking, learning rate, the prior",
        "One knob at a time on the wrist-camera video, everything else as in the "
        "scale-invariant probe above, all compared on the same held-out windows: dlam with "
        "`model.scale_invariant_relations=true` at 1500 steps (that probe's run, linked, and "
        "runs with training seeds 1 and 2), 3000 and 6000 steps (the learning-rate schedule "
        "spans each run), at 1500 steps with half the decoder's source tokens masked in "
        "training (`model_size.decoder_source_mask_ratio=0.5`), with twice the learning rate "
        "and with the prior ramped in over the first 750 steps "
        "(`model.prior_warmup_steps=750`, KL annealing, a departure); dlam_no_relations at "
        "1500 steps (the wrist-camera probe's run, linked), with the KL prior switched off "
        "(`model.prior_coef=0`), which asks whether the prior is what collapses it, and with "
        "the prior ramped in the same way. Made by "
        "`scripts/results/wrist_probes.sh`; the 3000-step, masked and learning-rate runs were "
        "made first by `scripts/protocol_probe.sh` with the same overrides and moved in. The "
        "masked run was paused while the chunk-latency benchmark ran, so it has no cost row; "
        "the others ran next to one other job, except the linked 1500-step dlam run, which "
        "shared the two cores with several.",
        False,
    ),
    "metaworld_gripper_probes2": (
        "Wrist-camera probes: the decoder's access to the latent",
        "lam and dlam (with `model.scale_invariant_relations=true`) on the wrist-camera video at "
        "1500 steps, each with `model_size.decoder_latent_broadcast=true` (a departure: a "
        "linear map of all K·d means is added to every source token of the decoder, a path to "
        "the latent that does not wait for attention to learn to read the K latent tokens) and "
        "without it (the wrist-camera and scale-invariant probes' own runs, linked). Made by "
        "`ROUND=2 scripts/results/wrist_probes.sh`; the two broadcast runs were finished outside "
        "the script (its job was stopped while they trained), so their wall times run from "
        "their logs' first line to the end of the process.",
        False,
    ),
    "metaworld_gripper_noisy": (
        "MetaWorld with the wrist camera, experts with held action noise",
        "The wrist-camera recipe (all 50 tasks, two episodes each, 150 steps, gripperPOV, "
        "64 px, k = 10) with Gaussian noise of standard deviation 0.5 added to the scripted "
        "experts' actions, each draw held for 10 steps (`data.action_noise_std=0.5 "
        "data.action_noise_hold_steps=10`, a change of the data, not of the method). A "
        "scripted expert is a function of the state, so on clean expert video the next frames "
        "follow largely from the current one, and a clean episode ends in a robot that holds "
        "still; held noise makes the motion over a gap something the source frame does not "
        "reveal, as a human operator's is. The probe target is the executed (noisy) action. "
        "lam, dlam_no_relations and dlam with scale-invariant relations, seed 0. Made by "
        "`CAMERA=gripperPOV STEPS=1500 NOISE=0.5 OUT=runs/results/metaworld_gripper_noisy "
        'EXTRA=model.scale_invariant_relations=true VARIANTS="lam dlam_no_relations dlam" '
        "scripts/results/metaworld.sh`; the collection was run first by hand with the "
        "script's collect overrides, and its wall time is the process's elapsed time.",
        False,
    ),
    "metaworld_gripper_noisy_probes": (
        "Noisy-expert probes: DLAM's prior, the decoder reading the means at unit scale, seeds",
        "On the noisy-expert wrist-camera video above, against its lam and dlam runs (linked), "
        "all dlam runs with scale-invariant relations, 1500 steps unless named: dlam with "
        "training seed 1; dlam with its KL prior switched off (`model.prior_coef=0`); dlam with "
        "`model_size.decoder_latent_norm=true` (a departure: the decoder divides the means by "
        "one scalar, their root mean square over the batch in training and a running average "
        "of it in evaluation, so that the scale to which the KL prior shrinks them does not set "
        "how strongly the decoder can use them; z = 0 still decodes as z = 0) with training "
        "seeds 0, 1 and 2, at 3000 steps, and with the composition and reversal weights ramped "
        "in over the first 750 steps (`model.relation_warmup_steps=750`). Made by "
        "`ROUND=3 scripts/results/wrist_probes.sh`.",
        False,
    ),
    "metaworld_gripper_noisy_norm": (
        "The six variants on the noisy-expert wrist-camera video, the decoder reading the means "
        "at unit scale",
        "The candidate protocol of issue 7, every variant with the same settings: the "
        "noisy-expert wrist-camera video, early fusion, `model.scale_invariant_relations=true` "
        "and `model_size.decoder_latent_norm=true` (both departures; the first changes only "
        "variants with relation terms), 1500 steps, seed 0. The dlam row is the noisy-expert "
        "probes' dlam_latent_norm run (linked: the same overrides; `REUSE=\"seed0/dlam=runs/"
        'results/metaworld_gripper_noisy_probes/seed0/dlam_latent_norm"` makes the link after '
        "checking that its saved config is this run's). Made by "
        f"`CAMERA=gripperPOV STEPS=1500 {_NOISY_NORM_ENV} "
        "OUT=runs/results/metaworld_gripper_noisy_norm scripts/results/metaworld.sh`.",
        True,
    ),
    "metaworld_gripper_noisy_norm_3000": (
        "The six variants under the candidate protocol at 3000 steps",
        "The section above with twice the steps: 3000 per variant, seed 0, each variant "
        "trained anew except dlam, whose row is the noisy-expert probes' dlam_latent_norm_3000 "
        "run (linked by the script after checking that its saved config is this run's). Made by "
        f"`CAMERA=gripperPOV STEPS=3000 {_NOISY_NORM_ENV} "
        'OUT=runs/results/metaworld_gripper_noisy_norm_3000 REUSE="seed0/dlam=runs/results/'
        'metaworld_gripper_noisy_probes/seed0/dlam_latent_norm_3000" '
        "scripts/results/metaworld.sh`.",
        True,
    ),
    "metaworld_gripper_noisy_norm_3000_seeds": (
        "LAM, ALAM and DLAM over three training seeds under the candidate protocol at 3000 steps",
        "The section above for lam, alam and dlam (the paper's main comparison) with training "
        "seeds 0, 1 and 2 (the data and the "
        "held-out windows are the same in every seed; seed 0 is the section above's runs, "
        "linked by the script after checking their saved configs). Made by "
        f"`CAMERA=gripperPOV STEPS=3000 {_NOISY_NORM_ENV} "
        'OUT=runs/results/metaworld_gripper_noisy_norm_3000_seeds VARIANTS="lam alam dlam" '
        'SEEDS="0 1 2" REUSE="seed0/lam=runs/results/metaworld_gripper_noisy_norm_3000/'
        "seed0/lam seed0/alam=runs/results/metaworld_gripper_noisy_norm_3000/seed0/alam "
        'seed0/dlam=runs/results/metaworld_gripper_noisy_probes/seed0/dlam_latent_norm_3000" '
        "scripts/results/metaworld.sh`.",
        True,
    ),
    "metaworld_gripper_noisy_norm_3000_rel001": (
        "ALAM and DLAM with a fifth of the paper's relation weights, three training seeds",
        "The section above's alam and dlam with the composition and reversal weights at 0.01 "
        "instead of the paper's 0.05 (`model.comp_coef=0.01 model.rev_coef=0.01`), training "
        "seeds 0, 1 and 2, everything else the same. With `scale_invariant_relations` each "
        "relation term is a relative error, not the paper's absolute discrepancy between means "
        "whose size the prior sets, so the paper's weight does not carry over to it; and in the "
        "section above ALAM, which is LAM with relation terms, has the smaller gap over z = 0 "
        f"in every seed. Made by `CAMERA=gripperPOV STEPS=3000 {_REL001_ENV} "
        'OUT=runs/results/metaworld_gripper_noisy_norm_3000_rel001 VARIANTS="alam dlam" '
        'SEEDS="0 1 2" scripts/results/metaworld.sh` (run as one job per variant with '
        "`PRETRAIN_ONLY=1`, then once more for the comparisons).",
        True,
    ),
    "metaworld_gripper_noisy_norm_3000_rel001_ablation": (
        "The four variants with relation terms at a fifth of the paper's relation weights "
        "(seeds 0 and 1)",
        "The section above's seeds 0 and 1 with dlam_mean_only and dlam_rho0 trained the same "
        "way, so that the ablation rows share the weights (alam and dlam are the section "
        "above's runs; the script links every run after checking its saved config). Made by "
        f"`CAMERA=gripperPOV STEPS=3000 {_REL001_ENV} "
        "OUT=runs/results/metaworld_gripper_noisy_norm_3000_rel001_ablation "
        'VARIANTS="alam dlam_mean_only dlam_rho0 dlam" SEEDS="0 1" REUSE="'
        + _rel001_links({0: _RELATION_VARIANTS, 1: _RELATION_VARIANTS})
        + '" scripts/results/metaworld.sh` (dlam_mean_only and dlam_rho0 were pretrained into '
        "the section above's folder with `PRETRAIN_ONLY=1`).",
        True,
    ),
    "metaworld_gripper_candidate": (
        "The six variants under the candidate protocol at a fifth of the paper's relation "
        "weights, three training seeds",
        "The candidate protocol of issue 7 as one table: all six variants, the noisy-expert "
        "wrist-camera video, early fusion, `model.scale_invariant_relations=true`, "
        "`model_size.decoder_latent_norm=true`, relation weights 0.01 (inert for lam and "
        "dlam_no_relations, which have no relation terms), 3000 steps, training seeds 0, 1 and "
        "2, every seed compared on the same held-out windows. alam and dlam (every seed) and "
        "dlam_mean_only and dlam_rho0 (seeds 0 and 1) are the two sections above's runs, linked "
        "by the script after checking their saved configs; lam, dlam_no_relations and seed 2 "
        "of dlam_mean_only and dlam_rho0 were pretrained for it, in two jobs side by side with "
        "`PRETRAIN_ONLY=1`. Made by "
        f"`CAMERA=gripperPOV STEPS=3000 {_REL001_ENV} "
        'OUT=runs/results/metaworld_gripper_candidate SEEDS="0 1 2" REUSE="'
        + _rel001_links({0: _RELATION_VARIANTS, 1: _RELATION_VARIANTS, 2: ("alam", "dlam")})
        + '" scripts/results/metaworld.sh`.',
        True,
    ),
}

#: ``{store folder: (source folder under runs/results, encoder benchmark, title, description)}``:
#: the policy evaluations, after the pretraining benchmarks; the encoder benchmark's collapse
#: verdicts label the latent streams.
POLICY_BENCHMARKS: dict[str, tuple[str, str, str, str]] = {
    "policy": (
        "policy",
        "metaworld",
        "Policy transfer on MetaWorld",
        "Flow-matching policies trained on the expert episodes of the MetaWorld benchmark "
        "above (same data, steps and seed), the joint ones with the latent means of that "
        "benchmark's frozen encoders as extra targets; only actions are executed. Made by "
        "`scripts/results/policy.sh`.",
    ),
    "policy_mt50": (
        "policy_mt50",
        "metaworld",
        "Policy transfer on MetaWorld: all four tiers (MT50)",
        "The policies of the section above, not retrained, evaluated on all 50 MT50 tasks "
        "(fewer episodes per task), so that every tier of the paper's Table 1 has a value. "
        "Made by `TRAINED=runs/results/policy SUITE=mt50 EPISODES=2 "
        "OUT=runs/results/policy_mt50 scripts/results/policy.sh`.",
    ),
    "libero_policy_eval": (
        "libero_policy/policies",
        "libero_policy",
        "Policy transfer on LIBERO-Object",
        "Flow-matching policies trained on the LIBERO-Object demonstrations of the benchmark "
        "above (sampled placements, so the evaluation's fixed init states are unseen; same "
        "data, steps and seed), the joint ones with the latent means of its frozen encoders "
        "as extra targets, evaluated with the openpi protocol's reduced trials; only actions "
        "are executed. Goal and Long have no scripted expert, so no demonstrations and no "
        "evaluation. Made by `scripts/results/libero_policy.sh`.",
    ),
}

_FIGURES = {
    "relations_vs_span.png": "relations_vs_span.png",
    "psnr_vs_span.png": "psnr_vs_span.png",
    "dlam/reconstruction_strip.png": "dlam_reconstruction_strip.png",
    "dlam/latent_pca.png": "dlam_latent_pca.png",
}


def _read_curve(path: Path) -> list[list[float]]:
    if not path.is_file():
        return []
    with path.open() as f:
        return [[float(step), float(value)] for step, value in csv.reader(f)]


def _run_facts(run_dir: Path) -> dict[str, Any]:
    """Steps, batch, wall time and the |μ| curve of one pretraining folder."""
    facts: dict[str, Any] = {}
    config = run_dir / ".hydra" / "config.yaml"
    if config.is_file():
        cfg = OmegaConf.load(config)
        facts["steps"] = int(cfg.trainer.steps)
        facts["batch_size"] = int(cfg.trainer.batch_size)
    if (run_dir / "wall_s").is_file():
        facts["wall_s"] = float((run_dir / "wall_s").read_text())
    facts["loc_abs_mean"] = _read_curve(run_dir / "logs" / "scalars" / "train" / "loc_abs_mean.csv")
    return facts


def gather_benchmark(source: Path, store: Path) -> int:
    """Copy one experiment folder's results into the store; returns the number of seeds found."""
    info = json.loads((source / "run_info.json").read_text())
    extra = {p.parent.name: float(p.read_text()) for p in source.glob("*/wall_s")}
    evaluation = [float(p.read_text()) for p in source.glob("seed*/compare/wall_s")]
    if evaluation:
        extra["evaluation"] = sum(evaluation)
    if extra:
        info["extra_wall_s"] = extra
    seeds = sorted(source.glob("seed*/compare/comparison.json"), key=lambda p: p.parts[-3])
    if not seeds:
        return 0
    if store.exists():
        shutil.rmtree(store)
    store.mkdir(parents=True)
    (store / "run_info.json").write_text(json.dumps(info, indent=2) + "\n")
    for comparison in seeds:
        seed_dir = comparison.parent.parent
        metrics = json.loads(comparison.read_text())
        overrides = OmegaConf.load(comparison.parent / ".hydra" / "config.yaml")
        runs = {
            name: _run_facts(Path(str(checkpoint)))
            for name, checkpoint in zip(overrides.names, overrides.checkpoints, strict=True)
        }
        payload = {"metrics": metrics, "runs": runs}
        (store / f"{seed_dir.name}.json").write_text(json.dumps(payload, indent=1) + "\n")
    first = seeds[0].parent
    for src, dst in _FIGURES.items():
        if (first / src).is_file():
            shutil.copyfile(first / src, store / dst)
    return len(seeds)


def gather_policies(source: Path, store: Path) -> int:
    """Copy the policy evaluations (``seed<s>/<policy>/eval/results.json``) into the store,
    with the training facts of the run whose checkpoint each evaluation names (which may live
    under another folder: a re-evaluation of trained policies)."""
    results = sorted(source.glob("seed*/*/eval/results.json"))
    if not results:
        return 0
    if store.exists():
        shutil.rmtree(store)
    store.mkdir(parents=True)
    shutil.copyfile(source / "run_info.json", store / "run_info.json")
    by_seed: dict[str, dict[str, dict[str, Any]]] = {}
    for path in results:
        run_dir = path.parent.parent
        seed = by_seed.setdefault(run_dir.parent.name, {"results": {}, "runs": {}})
        result = seed["results"][run_dir.name] = json.loads(path.read_text())
        checkpoint = Path(result["checkpoint"])
        in_run = checkpoint.parent.name == CHECKPOINTS_DIR
        facts = _run_facts(checkpoint.parents[1] if in_run else checkpoint)
        facts.pop("loc_abs_mean")
        if (path.parent / "wall_s").is_file():
            facts["eval_wall_s"] = float((path.parent / "wall_s").read_text())
        seed["runs"][run_dir.name] = facts
    for name, payload in by_seed.items():
        (store / f"{name}.json").write_text(json.dumps(payload, indent=1) + "\n")
    return len(by_seed)


def _policy_section(folder: Path, encoders: dict[str, str], title: str, description: str) -> str:
    info = json.loads((folder / "run_info.json").read_text())
    seeds = {int(p.stem[4:]): json.loads(p.read_text()) for p in sorted(folder.glob("seed*.json"))}
    settings = "\n".join(f"- {k}: `{v}`" for k, v in info.get("settings", {}).items())
    return "\n\n".join(
        [
            f"## {title}",
            description,
            f"- hardware: {info.get('hardware')}; commit `{info.get('commit')}`; started "
            f"{info.get('started')}\n{settings}",
            policy_tables(seeds, collapsed=encoders),
        ]
    )


def gather_bench(source: Path, store: Path) -> int:
    """Copy the benchmark printouts (``<cpu kind>/<name>.txt``, first line the command) into the
    store; returns how many."""
    files = sorted(source.glob("*/*.txt"))
    for path in files:
        target = store / path.parent.name / path.name
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(path, target)
    return len(files)


def _printouts(folder: Path) -> list[str]:
    """Each ``<name>.txt`` of ``folder`` (first line the command) as a command + output block."""
    blocks = []
    for path in sorted(folder.glob("*.txt")):
        command, _, output = path.read_text().partition("\n")
        blocks.append(f"`{command}`\n\n```text\n{output.strip()}\n```")
    return blocks


#: How the bench section names each kind of CPU (:func:`dlam.bench.timing.cpu_kind`): a heading
#: and what ``precision=auto`` runs there.
BENCH_CPU_KINDS = {
    "amx": (
        "Intel Xeon with AMX",
        "`precision=auto` runs bf16 here. These printouts predate the line naming the CPU; their "
        "one-thread bf16 matmul peak of about 1 TFLOP/s is AMX's.",
    ),
    "avx512_bf16": ("CPU with AVX512-BF16", "`precision=auto` runs bf16 here."),
    "avx512": ("CPU with AVX-512, no native bf16", "`precision=auto` runs fp32 here."),
    "avx2": ("AMD EPYC with AVX2 only", "`precision=auto` runs fp32 here (bf16 is emulated)."),
}


def _bench_section(folder: Path) -> str:
    kinds = sorted(path for path in folder.iterdir() if path.is_dir() and any(path.glob("*.txt")))
    blocks = []
    for kind in kinds:
        heading, note = BENCH_CPU_KINDS.get(kind.name, (kind.name, ""))
        blocks.extend([f"### {heading}", *([note] if note else []), *_printouts(kind)])
    return "\n\n".join(
        [
            "## Throughput, MFU and chunk latency",
            "The printout of `scripts/results/bench.sh` (one run per block), one subsection per "
            "kind of CPU, each in the precision `precision=auto` chooses there (timings compare "
            "only within a subsection): the pretraining configuration of the tables above "
            "(early fusion, batch 16, one thread) and the CPU preset as shipped (late fusion, "
            "batch 32) at one and two threads and compiled; `time_outside_matmuls` is the share "
            "of a profiled step spent in element-wise ops, copies and reductions, "
            "`matmul_only_mfu` the MFU if those took no time. `policy_chunk_latency` is the "
            "flow-matching actor's chunk generation at batch 1 (eager and compiled, in fp32 and, "
            "where the printout has them, bf16, alternating in one run). The wall-clock "
            "throughput of the actual runs is in each benchmark's cost table.",
            *blocks,
        ]
    )


def _experts_section(folder: Path) -> str:
    return "\n\n".join(
        [
            "## Scripted experts",
            "Success of the scripted experts that make the demonstrations (no demonstration "
            "files can be downloaded here): the command's printout, one line per task.",
            *_printouts(folder),
        ]
    )


def render_document(store: Path, doc: Path) -> str:
    """The whole document from the store (benchmarks without a folder are left out)."""
    notes = store / "notes.md"
    parts = [
        "# Results",
        "Generated by `python -m dlam.recipes.results` from the metrics files under "
        f"`{store.as_posix()}/` (one `seed<s>.json` per seed with every variant's `metrics.json`, "
        "and `run_info.json` with the commit, hardware and exact overrides). Rerun the "
        "experiments with `scripts/results/{synthetic,protocol,metaworld,libero,libero_policy,"
        "policy,bench}.sh`. "
        "Across seeds a cell is mean ± sample standard deviation.",
    ]
    if notes.is_file():
        parts.append(notes.read_text().strip())
    encoders: dict[str, dict[str, str]] = {}
    for name, (title, description, comparison) in BENCHMARKS.items():
        folder = store / name
        if not (folder / "run_info.json").is_file():
            continue
        bench = load_benchmark(folder, figures_relative_to=doc.parent)
        parts.append(
            render_benchmark(bench, title=title, description=description, comparison=comparison)
        )
        encoders[name] = {
            v: f"collapsed in {c}/{len(bench.seeds)} seeds"
            for v, c in ((v, bench.collapsed_count(v)) for v in bench.variants)
        }
    for name, (_, encoder_bench, title, description) in POLICY_BENCHMARKS.items():
        if (store / name / "run_info.json").is_file():
            section = _policy_section(
                store / name, encoders.get(encoder_bench, {}), title, description
            )
            parts.append(section)
    if any((store / "experts").glob("*.txt")):
        parts.append(_experts_section(store / "experts"))
    if any((store / "bench").glob("*/*.txt")):
        parts.append(_bench_section(store / "bench"))
    return "\n\n".join(parts) + "\n"


def main(argv: list[str] | None = None) -> None:
    """The ``dlam-results`` entry point."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=Path, default=Path("runs/results"))
    parser.add_argument("--store", type=Path, default=Path("docs/results"))
    parser.add_argument("--out", type=Path, default=Path("docs/RESULTS.md"))
    parser.add_argument("--no-gather", action="store_true", help="render from the store only")
    args = parser.parse_args(argv)
    if not args.no_gather:
        for name in BENCHMARKS:
            source = args.runs / name
            if (source / "run_info.json").is_file():
                found = gather_benchmark(source, args.store / name)
                print(f"[dlam-results] {name}: {found} seed(s) from {source}")
        for name, (source, *_) in POLICY_BENCHMARKS.items():
            if (args.runs / source / "run_info.json").is_file():
                found = gather_policies(args.runs / source, args.store / name)
                print(f"[dlam-results] {name}: {found} seed(s) of policies from {source}")
        found = gather_bench(args.runs / "bench", args.store / "bench")
        print(f"[dlam-results] bench: {found} printout(s)")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(render_document(args.store, args.out))
    print(f"[dlam-results] wrote {args.out}")


if __name__ == "__main__":
    main()
