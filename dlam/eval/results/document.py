"""One pretraining benchmark's section of the results, and the provenance lines of any page."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from dlam.eval.results.claims import acceptance, claim_checks, informative_variants
from dlam.eval.results.pretrain_tables import (
    ablation_table,
    cost_table,
    gap_by_span_table,
    informativeness_table,
    reconstruction_table,
    relations_table,
    unknown_wall_runs,
    variance_table,
)
from dlam.eval.results.split_comparison import (
    check_same_checkpoints,
    split_claims_table,
    split_table,
)
from dlam.eval.results.store import ABLATION_VARIANTS, Benchmark
from dlam.eval.results.variance_rule import NOT_MOVED_RULE
from dlam.eval.tables import markdown_table

__all__ = ["provenance_lines", "render_benchmark"]


def _made_line(made: dict[str, Any]) -> str:
    """Hardware, threads, torch, commit and start of a run_info or a seed's ``made``."""
    return (
        f"{made.get('hardware')}, {made.get('threads')} thread(s) per run, "
        f"torch {made.get('torch')}; commit `{made.get('commit')}`"
        + (" (with uncommitted changes)" if made.get("dirty") else "")
        + f"; started {made.get('started')}"
    )


def provenance_lines(
    info: dict[str, Any],
    made_by_seed: dict[int | str, dict[str, Any]],
    line: Callable[[dict[str, Any]], str] = _made_line,
) -> list[str]:
    """The provenance of a page's seeds: one ``- hardware:`` line when every seed was made
    alike, else one ``- seed <s>:`` line per seed (seeds made in different sessions); a seed
    without ``made`` (an older store) was made by ``info`` (the store's run_info, that of the
    latest gather)."""
    lines = {seed: line(made or info) for seed, made in made_by_seed.items()}
    if len(set(lines.values())) <= 1:
        return [f"- hardware: {next(iter(lines.values()), line(info))}"]
    return [f"- seed {seed}: {text}" for seed, text in lines.items()]


def render_benchmark(
    bench: Benchmark,
    *,
    title: str,
    description: str,
    comparison: bool = True,
    validation: Benchmark | None = None,
) -> str:
    """One benchmark's section: provenance, informativeness, then (with ``comparison``) the
    acceptance check and — only when the latents are informative — the paper-style comparison
    and the claim checks; last the training cost.

    With ``validation`` (the section whose checkpoints ``bench`` evaluates on a test split), the
    measures and the claims of both come first, side by side, and the training cost is left to
    that section: the wall time counts this benchmark's own steps only.

    Raises:
        CheckpointMismatch: ``bench``'s runs are not ``validation``'s checkpoints.
    """
    info = bench.run_info
    seeds = ", ".join(str(s.seed) for s in bench.seeds)
    settings = info.get("settings", {})
    provenance = [
        f"- seeds: {seeds}; variants: {', '.join(bench.variants)}",
        *provenance_lines(info, {s.seed: s.made for s in bench.seeds}),
    ]
    provenance += [
        f"- {key}: `{value}`" for key, value in settings.items() if key not in ("variants", "seeds")
    ]
    provenance.append(_wall_time_line(bench, validation))
    parts = [f"## {title}", description, "\n".join(provenance)]
    if validation is not None:
        check_same_checkpoints(bench, validation)
        parts += [
            f"### Beside the validation windows (`{validation.name}`: the same checkpoints)",
            split_table(bench, validation),
            "Each cell is `validation / test`, measured as in the tables below (the checkpoints' "
            "weights checked to be the same by their sha256). The copy-source PSNR is the "
            "baseline of each split's own frames.",
            split_claims_table(bench, validation),
        ]
    parts += ["### Informativeness (is the latent used at all?)", informativeness_table(bench)]
    parts.append(
        "Gaps: PSNR of decoding with the true z minus decoding with z = 0 / with another window's "
        "z, averaged over spans 1k–5k. Active dims: fraction of the K·d dimensions whose mean KL "
        "to N(0, 1) exceeds the threshold (point variants: variance of the mean across "
        "transitions). Probe R²: ridge probe from the k-gap means to the true summed action "
        "(MetaWorld) or displacement (synthetic), held-out episodes."
    )
    parts += [
        "True z − z = 0 by span (dB; in brackets the PSNR of decoding with z = 0):",
        gap_by_span_table(bench),
        "### Learned variance and ρ (have they moved from their initial values?)",
        variance_table(bench),
        "σ is the per-dimension standard deviation exp(ℓ/2) of the held-out k-gap transitions "
        "(ℓ the log-variance), ρ the shared correlation of the normalized composition operator. "
        f"{NOT_MOVED_RULE}. Claims about the learned variance (full DLAM against dlam_mean_only) "
        "or ρ (against dlam_rho0) read *not testable here* where the full DLAM's σ or ρ did not "
        "move.",
    ]
    if comparison:
        parts += _comparison_parts(bench)
    if validation is None:
        parts += ["### Cost", cost_table(bench)]
    return "\n\n".join(p for p in parts if p)


def _wall_time_line(bench: Benchmark, validation: Benchmark | None) -> str:
    """The section's wall time: its runs' training (unless ``validation`` trained them) and its
    other steps (collection, evaluation)."""
    extra = ", ".join(f"{k} {v / 60:.1f} min" for k, v in bench.extra_wall_s.items())
    total = sum(bench.extra_wall_s.values())
    if validation is None:
        total += sum(r.get("wall_s", 0) for s in bench.seeds for r in s.runs.values())
        detail = f" (of which {extra})" if extra else ""
        unknown = [f"{v} of seed {seed}" for seed, v, _ in unknown_wall_runs(bench)]
        if unknown:
            detail += f", without the training of {', '.join(unknown)} (wall time unknown)"
    else:
        detail = (f" ({extra})" if extra else "") + (
            f"; the checkpoints' training is counted in `{validation.name}`"
        )
    return f"- wall time: {total / 60:.1f} min in all{detail}"


def _comparison_parts(bench: Benchmark) -> list[str]:
    parts = [
        "### Acceptance (the latent-use criteria)",
        markdown_table(["criterion", "status"], [list(a) for a in acceptance(bench)]),
    ]
    informative = informative_variants(bench)
    if len(informative) < len(bench.variants):
        collapsed = [v for v in bench.variants if v not in informative]
        parts.append(
            f"Collapsed in a majority of seeds: {', '.join(collapsed)}. "
            + (
                "The paper-style comparison below is shown for completeness; rows of collapsed "
                "variants measure a latent the decoder does not use."
                if informative
                else "Every variant collapsed, so no paper-style comparison is shown: it would "
                "compare latents that the decoder ignores. The full metrics are in the seed "
                "files of this benchmark."
            )
        )
    if informative:
        figures = "\n\n".join(f"![{name}]({path})" for name, path in bench.figures.items())
        parts += [
            "### Relation residuals by span band (length-aware probe; lower is better)",
            relations_table(bench),
            "### Reconstruction over 3k–5k",
            reconstruction_table(bench),
            *(
                [
                    "### Ablation layout (paper Table 3): cumulative decoding, averaged over 3k–5k",
                    ablation_table(bench),
                ]
                if sum(v in bench.variants for v in ABLATION_VARIANTS) > 1
                else []
            ),
            "### The paper's claims, checked",
            markdown_table(["claim", "verdict"], [list(c) for c in claim_checks(bench)]),
            figures,
        ]
    return parts
