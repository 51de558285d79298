"""A picture of the population: score histogram per load, percentiles and the real fleet.

One panel per load: the histogram of the synthetic customers' scores on a
logarithmic axis, each requested percentile as a line with its bootstrap
interval shaded, and with the real fleet its customers as ticks along the
bottom and its design-relevant customers as markers. With the real fleet
the panels are per 1,000 km (as the comparison); otherwise in the report's
unit.

Needs matplotlib (the ``plot`` extra); without it :func:`require_matplotlib`
raises :class:`fleet.errors.FleetConfigError` saying how to install it. Uses
the Agg backend. Imports numpy, :mod:`fleet` and, lazily, matplotlib.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from fleet.errors import FleetConfigError
from fleet.population.bootstrap import quantile_interval
from fleet.population.inputs import FleetScores
from fleet.population.report import PopulationReport
from fleet.population.scores import PopulationScores

__all__ = ["plot_population", "require_matplotlib"]


def _pyplot() -> Any:
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        raise FleetConfigError("--plot needs matplotlib: pip install 'motoprofile[plot]', or "
                               "leave --plot out") from None
    return plt


def require_matplotlib() -> None:
    """Raise :class:`fleet.errors.FleetConfigError` now if matplotlib is missing."""
    _pyplot()


def plot_population(path: str | Path, report: PopulationReport, scores: PopulationScores,
                    fleet: FleetScores | None = None) -> None:
    """Write the picture (PNG) of ``report`` to ``path``."""
    plt = _pyplot()
    per_km = fleet is not None or report.per_1000_km
    values = scores.per_1000_km() if per_km else scores.damage_score
    unit = "damage score per 1000 km" if per_km else report.unit
    n = len(report.loads)
    fig, axes = plt.subplots(n, 1, figsize=(8, 2.8 * n), squeeze=False)
    rng = np.random.default_rng([report.seed, 0xB007])
    for ax, (j, load) in zip(axes[:, 0], enumerate(report.loads), strict=True):
        v = values[:, j]
        positive = v[v > 0]
        if positive.size == 0:
            ax.text(0.5, 0.5, "every score is 0", ha="center", transform=ax.transAxes)
            ax.set_title(load.load)
            continue
        lo, hi = positive.min(), positive.max()
        bins = np.geomspace(lo, hi * 1.0001, 80) if hi > lo else np.array([lo * 0.9, lo * 1.1])
        ax.hist(positive, bins=bins, color="#9ecae1", edgecolor="none")
        ax.set_xscale("log")
        for p in load.percentiles:
            x, ci_low, ci_high = p.damage_score, p.ci_low, p.ci_high
            if per_km and not report.per_1000_km:  # the report's values are per year
                q = quantile_interval(v, p.percentile, replicates=report.replicates,
                                      confidence=report.confidence, rng=rng)
                x, ci_low, ci_high = q.value, q.ci_low, q.ci_high
            ax.axvline(x, color="#08519c", lw=1.2)
            if ci_low is not None and ci_high is not None:
                ax.axvspan(ci_low, ci_high, color="#08519c", alpha=0.2, lw=0)
            ax.annotate(f"P{p.percentile:g}", (x, 1), xycoords=("data", "axes fraction"),
                        xytext=(3, -12), textcoords="offset points", color="#08519c")
        if fleet is not None and load.fleet is not None:
            real = fleet.per_1000_km()[:, j]
            real = real[real > 0]
            ax.plot(real, np.zeros_like(real), "|", color="#a50f15", ms=12,
                    transform=ax.get_xaxis_transform(), label="real customers")
            for fp in load.fleet.percentiles:
                ax.plot([fp.damage_score_per_1000_km], [0.5], "v", color="#a50f15",
                        transform=ax.get_xaxis_transform(),
                        label=f"real P{fp.percentile:g}: {fp.vehicle_id}")
            ax.legend(loc="upper left", fontsize=8)
        ax.set_title(f"{load.load} ({load.kind})")
        ax.set_xlabel(unit)
        ax.set_ylabel("customers")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
