"""The paper's representation claims and the latent-use criteria, checked on a benchmark."""

from __future__ import annotations

import math
import statistics
from collections.abc import Callable, Mapping
from dataclasses import dataclass, replace
from typing import Any

from dlam.eval.results.cells import RECONSTRUCTION_BAND, band_value, info_value, seed_cell
from dlam.eval.results.store import ABLATION_VARIANTS, Benchmark, Metrics
from dlam.eval.results.variance_rule import moved

__all__ = [
    "VERDICTS",
    "Claim",
    "acceptance",
    "claim_checks",
    "claims",
    "informative_variants",
]

#: The verdicts of a claim, in the order the headline counts them.
VERDICTS = ("holds", "partly", "fails", "not testable here", "n/a")


@dataclass(frozen=True)
class Claim:
    """One of the paper's claims checked on a benchmark.

    Attributes:
        claim: the claim, in words.
        verdict: one of :data:`VERDICTS`.
        detail: what the verdict rests on (spans, the seed-paired difference, ...).
        seeds_better: in how many seeds the claim holds (at every span, or better on the band);
            ``None`` where nothing was compared.
        seeds: of how many seeds.
        concerns: ``"variance"`` or ``"rho"`` for a claim about DLAM's learned variance or ρ.
        within_spread: a claim that holds in every seed by less than the seeds' spread.
    """

    claim: str
    verdict: str
    detail: str
    seeds_better: int | None = None
    seeds: int | None = None
    concerns: str | None = None
    within_spread: bool = False

    @property
    def text(self) -> str:
        """The verdict cell of the claims table."""
        verdict = self.verdict + (", within the seed spread" if self.within_spread else "")
        return f"{verdict}: {self.detail}" if self.detail else verdict


def _per_span(get: Callable[[Metrics], list[Any]]) -> Callable[[Metrics], list[float]]:
    return lambda m: [x if isinstance(x, int | float) else math.nan for x in get(m)]


def _span_claim(
    bench: Benchmark,
    claim: str,
    pair: tuple[str, str],
    curve: Callable[[Metrics], list[float]],
    lower: bool,
    *,
    skip: int = 0,
) -> Claim:
    """Whether ``a`` beats ``b`` (``pair``) at every span (after the first ``skip``), per seed and
    on the seed mean."""
    a, b = pair

    def wins(ca: list[float], cb: list[float]) -> list[bool]:
        pairs = list(zip(ca, cb, strict=True))[skip:]
        return [(x < y) if lower else (x > y) for x, y in pairs]

    curves = [(curve(s.metrics[a]), curve(s.metrics[b])) for s in bench.seeds]
    per_seed = [all(wins(ca, cb)) for ca, cb in curves]
    mean_a = [statistics.fmean(c) for c in zip(*(ca for ca, _ in curves), strict=True)]
    mean_b = [statistics.fmean(c) for c in zip(*(cb for _, cb in curves), strict=True)]
    on_mean = wins(mean_a, mean_b)
    verdict = "holds" if all(on_mean) else ("fails" if not any(on_mean) else "partly")
    detail = (
        f"at {sum(on_mean)}/{len(on_mean)} spans on the seed mean; at every span in "
        f"{sum(per_seed)}/{len(per_seed)} seeds"
    )
    return Claim(claim, verdict, detail, sum(per_seed), len(per_seed))


def _band_claim(
    bench: Benchmark,
    claim: str,
    pair: tuple[str, str],
    get: Callable[[Metrics], Any],
    lower: bool,
    digits: int,
) -> Claim:
    """Seed-paired difference ``a − b`` (``pair``) over a band and in how many seeds ``a`` is
    better."""
    a, b = pair
    pairs = [(get(s.metrics[a]), get(s.metrics[b])) for s in bench.seeds]
    diffs = [x - y for x, y in pairs if isinstance(x, int | float) and isinstance(y, int | float)]
    if not diffs:
        return Claim(claim, "n/a", "")
    better = sum((d < 0) if lower else (d > 0) for d in diffs)
    mean = statistics.fmean(diffs)
    spread = statistics.stdev(diffs) if len(diffs) > 1 else 0.0
    verdict = "holds" if better == len(diffs) else ("fails" if better == 0 else "partly")
    within = verdict == "holds" and len(diffs) > 1 and abs(mean) <= spread
    delta = seed_cell(diffs, digits, signed=True)
    detail = f"Δ = {delta}; better in {better}/{len(diffs)} seeds"
    return Claim(claim, verdict, detail, better, len(diffs), within_spread=within)


#: Which learned quantity an ablation row removes: the claims against it concern that quantity.
_ABLATION_CONCERNS = {"dlam_mean_only": "variance", "dlam_rho0": "rho"}


def _untestable(claim: Claim, moves: Mapping[str, bool | None]) -> Claim:
    """``claim`` marked "not testable here" when it concerns a quantity that did not move."""
    if claim.concerns is None or moves.get(claim.concerns) is not False:
        return claim
    what = "σ did not move from 1" if claim.concerns == "variance" else "ρ did not move from 0"
    detail = f"{what}; measured {claim.text}"
    return replace(claim, verdict="not testable here", detail=detail, within_spread=False)


def claims(bench: Benchmark) -> list[Claim]:
    """The paper's representation claims, each with a verdict computed from the metrics; claims
    about DLAM's learned variance or ρ are "not testable here" when it did not move
    (:data:`NOT_MOVED_RULE`).

    Returns:
        one :class:`Claim` per claim whose variants the benchmark holds.
    """
    have = set(bench.variants)
    out: list[Claim] = []
    rel = {k: _per_span(lambda m, k=k: m["relations"][k]["mean"]) for k in ("r_comp", "r_rev")}
    for other in ("alam", "lam"):
        if {"dlam", other} <= have:
            # one segment composes to itself: R_comp is 0 for every model at span 1k
            for key, label, skip in (("r_comp", "R_comp", 1), ("r_rev", "R_rev", 0)):
                claim = f"DLAM's {label} is below {other.upper()}'s at every span" + (
                    " from 2k" if skip else ""
                )
                pair = ("dlam", other)
                out.append(_span_claim(bench, claim, pair, rel[key], lower=True, skip=skip))
    if {"dlam", "alam"} <= have:
        for mode in ("direct", "cumulative"):
            curve = _per_span(lambda m, mode=mode: m["reconstruction"][mode]["psnr"]["mean"])
            claim = f"DLAM's {mode} PSNR is above ALAM's at every span"
            out.append(_span_claim(bench, claim, ("dlam", "alam"), curve, lower=False))
    if "dlam" in have:
        moves = moved(bench)
        for key, label, lower, digits in (
            ("cumulative_psnr", "cumulative PSNR", False, 3),
            ("r_comp", "R_comp", True, 4),
            ("r_rev", "R_rev", True, 4),
        ):
            for other in (v for v in ABLATION_VARIANTS[:-1] if v in have):
                claim = f"Ablation (3k–5k): full DLAM beats {other} on {label}"
                get = band_value(RECONSTRUCTION_BAND, key)
                checked = _band_claim(bench, claim, ("dlam", other), get, lower, digits)
                checked = replace(checked, concerns=_ABLATION_CONCERNS.get(other))
                out.append(_untestable(checked, moves))
    return out


def claim_checks(bench: Benchmark) -> list[tuple[str, str]]:
    """:func:`claims` as ``(claim, verdict cell)`` pairs, the rows of the claims table."""
    return [(c.claim, c.text) for c in claims(bench)]


def acceptance(bench: Benchmark, *, min_gap_db: float = 3.0) -> list[tuple[str, str]]:
    """The latent-use criteria: every variant's z-vs-z=0 gap ≥ ``min_gap_db`` (on the seed mean,
    naming the seeds below it); DLAM's R_rev < 1 in every seed."""
    out, gap = [], info_value("gap_zero_db_mean")
    for v in bench.variants:
        gaps = bench.values(v, gap)
        below = [s.seed for s in bench.seeds if not gap(s.metrics[v]) >= min_gap_db]  # NaN too
        if not gaps or statistics.fmean(gaps) < min_gap_db:
            status = "not met"
        elif below:
            status = f"met on the seed mean; below it in seed {', '.join(map(str, below))}"
        else:
            status = "met in every seed" if len(bench.seeds) > 1 else "met"
        out.append((f"{v}: z-vs-z=0 gap ≥ {min_gap_db:g} dB", status))
    if "dlam" in bench.variants:
        r_rev = bench.values("dlam", band_value("1k-2k", "r_rev"))
        ok = bool(r_rev) and max(r_rev) < 1.0
        out.append(("dlam: R_rev (1k–2k) below 1 in every seed", "met" if ok else "not met"))
    return out


def informative_variants(bench: Benchmark) -> list[str]:
    """Variants whose latent is not flagged collapsed in a majority of seeds."""
    n = len(bench.seeds)
    return [v for v in bench.variants if 2 * bench.collapsed_count(v) < n]
