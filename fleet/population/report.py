"""The population report: design-relevant scores with intervals, persona shares, the real fleet.

Per load: the damage score at each requested percentile by the
nearest-rank rule of the fleet ranking (:func:`fleet.services.ranking.
nearest_rank`) with its percentile bootstrap interval
(:mod:`fleet.population.bootstrap`) and the persona of that synthetic
customer; the mean; the uncovered seconds (time in null cells, no damage
score there); each persona's share among the top ``top_percent`` % most
damaging customers. Scores are per year, or per 1,000 km with
``per_1000_km``.

With the real fleet: its customers ranked with the same matrices per
1,000 km (their logs cover arbitrary distances), the design-relevant real
customer at each percentile (rank order of the ranking: score descending,
then vehicle_id) and where that score lies in the population's per-1,000 km
distribution (percent of synthetic customers at or below it).

:func:`report_json` gives the ``motoprofile.population-report/1`` document,
:func:`report_table` the terminal text. Imports numpy and :mod:`fleet`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from fleet.population.bootstrap import quantile_interval
from fleet.population.inputs import FleetScores
from fleet.population.sampling import Population
from fleet.population.scores import PopulationScores, top_persona_shares
from fleet.services.ranking import nearest_rank
from onboard.damage_matrix import DamageMatrix

__all__ = ["SCHEMA", "FleetComparison", "FleetPercentile", "LoadResult", "PercentileResult",
           "PopulationReport", "build_report", "report_json", "report_table"]

SCHEMA = "motoprofile.population-report/1"
BOOTSTRAP_METHOD = ("percentile bootstrap; replicates drawn from the exact resampling "
                    "distribution of the order statistic (binomial identity)")


@dataclass(frozen=True)
class PercentileResult:
    """The synthetic design-relevant customer at ``percentile`` (ascending ``ordinal``)."""

    percentile: float
    ordinal: int
    damage_score: float
    ci_low: float | None
    ci_high: float | None
    persona: str


@dataclass(frozen=True)
class FleetPercentile:
    """The real design-relevant customer at ``percentile`` and its place in the population."""

    percentile: float
    vehicle_id: str
    rank: int
    damage_score_per_1000_km: float
    population_percentile: float
    population_score_per_1000_km: float


@dataclass(frozen=True)
class FleetComparison:
    """The stored customers of one load, per 1,000 km."""

    customers: int
    without_distance: int
    uncovered_s: float
    percentiles: tuple[FleetPercentile, ...]


@dataclass(frozen=True)
class LoadResult:
    """Everything the report says about one load (see the module docstring)."""

    load: str
    kind: str
    statistic: str
    origin: str
    mean: float
    percentiles: tuple[PercentileResult, ...]
    top_customers: int
    top_shares: dict[str, float]
    uncovered_s: float
    uncovered_share: float
    customers_with_uncovered: int
    fleet: FleetComparison | None


@dataclass(frozen=True)
class PopulationReport:
    customers: int
    seed: int
    personas_source: str
    persona_shares: dict[str, float]
    persona_customers: dict[str, int]
    per_1000_km: bool
    replicates: int
    confidence: float
    top_percent: float
    loads: tuple[LoadResult, ...]

    @property
    def unit(self) -> str:
        return "damage score per 1000 km" if self.per_1000_km else "damage score per year"


def _fleet(fleet: FleetScores, j: int, population_per_km_sorted: np.ndarray,
           percentiles: Sequence[float]) -> FleetComparison:
    y = fleet.per_1000_km()[:, j]
    m = y.size
    rows = []
    if m:
        order = np.lexsort((np.asarray(fleet.vehicle_id), -y))  # the ranking's rank order
        n = population_per_km_sorted.size
        for p in percentiles:
            rank = m - nearest_rank(p, m) + 1
            i = int(order[rank - 1])
            at_or_below = np.searchsorted(population_per_km_sorted, y[i], side="right")
            rows.append(FleetPercentile(
                p, fleet.vehicle_id[i], rank, float(y[i]), 100.0 * float(at_or_below) / n,
                float(population_per_km_sorted[nearest_rank(p, n) - 1])))
    return FleetComparison(m, int(np.count_nonzero(fleet.distance_m <= 0)),
                           float(fleet.uncovered_s[:, j].sum()), tuple(rows))


def build_report(population: Population, scores: PopulationScores,
                 matrices: Sequence[tuple[DamageMatrix, str]], percentiles: Sequence[float], *,
                 per_1000_km: bool = False, replicates: int = 2000, confidence: float = 0.95,
                 top_percent: float = 5.0, fleet: FleetScores | None = None) -> PopulationReport:
    """Assemble the report; the bootstrap is seeded from the population's seed."""
    for p in percentiles:
        nearest_rank(p, 1)  # checks the range before any work
    names = population.personas.names
    rng = np.random.default_rng([population.seed, 0xB007])
    values = scores.per_1000_km() if per_1000_km else scores.damage_score
    per_km = scores.per_1000_km()
    loads = []
    for j, (matrix, origin) in enumerate(matrices):
        v = values[:, j]
        order = np.argsort(v, kind="stable")
        ranked = v[order]
        rows = []
        for p in percentiles:
            q = quantile_interval(ranked, p, replicates=replicates, confidence=confidence,
                                  rng=rng, presorted=True)
            who = names[int(population.persona_index[order[q.ordinal - 1]])]
            rows.append(PercentileResult(p, q.ordinal, q.value, q.ci_low, q.ci_high, who))
        k, shares = top_persona_shares(v, population.persona_index, len(names), top_percent,
                                       order)
        unc = scores.uncovered_s[:, j]
        total_s = float(unc.sum() + scores.counted_s[:, j].sum())
        loads.append(LoadResult(
            matrix.load, matrix.kind, matrix.statistic, origin, float(v.mean()), tuple(rows), k,
            dict(zip(names, map(float, shares), strict=True)), float(unc.sum()),
            float(unc.sum()) / total_s if total_s > 0 else 0.0, int(np.count_nonzero(unc > 0)),
            None if fleet is None else _fleet(fleet, j, np.sort(per_km[:, j]), percentiles)))
    counts = population.persona_counts()
    return PopulationReport(
        population.n_customers, population.seed, population.personas.source,
        {p.name: p.share for p in population.personas.personas},
        dict(zip(names, map(int, counts), strict=True)), per_1000_km, replicates, confidence,
        top_percent, tuple(loads))


def report_json(r: PopulationReport) -> dict[str, Any]:
    """The ``motoprofile.population-report/1`` document of a report."""
    def load_doc(x: LoadResult) -> dict[str, Any]:
        doc: dict[str, Any] = {
            "load": x.load, "kind": x.kind, "statistic": x.statistic, "matrix": x.origin,
            "mean": x.mean,
            "percentiles": [{"percentile": p.percentile, "ordinal": p.ordinal,
                             "damage_score": p.damage_score, "ci_low": p.ci_low,
                             "ci_high": p.ci_high, "persona": p.persona}
                            for p in x.percentiles],
            "top": {"percent": r.top_percent, "customers": x.top_customers,
                    "persona_shares": x.top_shares},
            "uncovered_seconds": x.uncovered_s, "uncovered_share": x.uncovered_share,
            "customers_with_uncovered": x.customers_with_uncovered,
        }
        if x.fleet is not None:
            f = x.fleet
            doc["fleet"] = {
                "customers": f.customers, "without_distance": f.without_distance,
                "uncovered_seconds": f.uncovered_s, "unit": "damage score per 1000 km",
                "design_relevant": [
                    {"percentile": p.percentile, "vehicle_id": p.vehicle_id, "rank": p.rank,
                     "damage_score": p.damage_score_per_1000_km,
                     "population_percentile": p.population_percentile,
                     "population_damage_score": p.population_score_per_1000_km}
                    for p in f.percentiles]}
        return doc

    return {
        "schema": SCHEMA, "customers": r.customers, "seed": r.seed,
        "personas": {"source": r.personas_source,
                     "personas": [{"name": n, "share": r.persona_shares[n],
                                   "customers": r.persona_customers[n]}
                                  for n in r.persona_shares]},
        "unit": r.unit, "per_1000_km": r.per_1000_km, "percentile_rule": "nearest rank",
        "bootstrap": {"replicates": r.replicates, "confidence": r.confidence,
                      "method": BOOTSTRAP_METHOD},
        "loads": [load_doc(x) for x in r.loads],
    }


def _ci(p: PercentileResult) -> str:
    if p.ci_low is None or p.ci_high is None:
        return ""
    return f"[{p.ci_low:.4g}, {p.ci_high:.4g}]"


def report_table(r: PopulationReport) -> str:
    """The report as text for a terminal."""
    out = [f"population of {r.customers} synthetic customers (seed {r.seed}) from "
           f"{r.personas_source}"]
    out.append(f"  {'persona':<12} {'share':>6} {'customers':>10}")
    for n, share in r.persona_shares.items():
        out.append(f"  {n:<12} {share:>6.2f} {r.persona_customers[n]:>10}")
    ci = (f"{100 * r.confidence:g} % bootstrap intervals (B = {r.replicates})"
          if r.replicates else "no bootstrap intervals")
    out.append(f"{r.unit}; percentiles by nearest rank; {ci}")
    for x in r.loads:
        out.append("")
        out.append(f"{x.load} ({x.kind}, {x.statistic}, {x.origin})")
        for p in x.percentiles:
            out.append(f"  P{p.percentile:<5g} {p.damage_score:>12.5g}  {_ci(p):<26} "
                       f"persona of the customer: {p.persona}")
        out.append(f"  mean {x.mean:.5g}; uncovered {x.uncovered_s:.0f} s "
                   f"({100 * x.uncovered_share:.2f} % of the time, in "
                   f"{x.customers_with_uncovered} customers)")
        shares = ", ".join(f"{n} {100 * s:.1f} %" for n, s in x.top_shares.items())
        out.append(f"  top {r.top_percent:g} % ({x.top_customers} customers): {shares}")
        if x.fleet is not None:
            f = x.fleet
            if not f.customers:
                out.append("  real fleet: no stored customers")
                continue
            out.append(f"  real fleet per 1000 km: {f.customers} customers "
                       f"({f.without_distance} without distance, uncovered "
                       f"{f.uncovered_s:.0f} s)")
            for fp in f.percentiles:
                out.append(f"    P{fp.percentile:<5g} {fp.vehicle_id} (rank {fp.rank}) "
                           f"{fp.damage_score_per_1000_km:.5g} -> at population percentile "
                           f"{fp.population_percentile:.1f} (population P{fp.percentile:g}: "
                           f"{fp.population_score_per_1000_km:.5g})")
    return "\n".join(out)
