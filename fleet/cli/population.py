"""``motoprofile fleet population``: a Monte Carlo customer population and its scores."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable

from fleet.cli._common import add_database_argument

DESCRIPTION = """\
Draw a synthetic customer population from personas (thesis Section 5.5):
per persona, distributions of yearly distance (lognormal), ISO 8608 class
mix (Dirichlet), speed per class (normal, capped at the rider's v(r)),
curve time and curvature (curve speed capped at sqrt(g_th g / c), Eq. 4.12).
Every synthetic customer gets a year's histograms n_ij and a damage score
d_tot = sum n_ij d_ij per load (Eq. 4.2 vertical, Eq. 5.6 lateral); seconds
in null matrix cells are reported as uncovered, not counted as zero damage.

Reports per load the damage score at each --percentile (nearest rank, as
'fleet rank') with a percentile bootstrap interval, the persona of that
customer and the personas' shares among the top --top-percent. With
--compare-fleet the stored real customers are ranked with the same
matrices per 1,000 km and each real design-relevant customer is placed in
the population's per-1,000 km distribution.

Matrices: the newest of every stored load (--database), or --matrices
files/folders as 'replay damage-matrix -o DIR' writes them; of one
--statistic (median unless told otherwise: the statistic of the per-second
damages in a cell, thesis Table 4.7), which the report names. Personas: the
shipped fleet/data/personas.toml, whose comments document every key.
"""

EPILOG = """\
examples:
  motoprofile fleet population --matrices matrices/ --customers 100000
  motoprofile fleet population --personas my-personas.toml --percentile 90 --percentile 99 \\
      --load fz_front_n --json
  motoprofile fleet population --compare-fleet --plot population.png
"""

MAX_CUSTOMERS = 10_000_000


def add_parser(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    p = sub.add_parser("population", help="Monte Carlo customer population from personas",
                       description=DESCRIPTION, epilog=EPILOG,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--personas", metavar="FILE.toml",
                   help="persona distributions (default: the shipped fleet/data/personas.toml)")
    p.add_argument("--customers", type=int, default=100_000, metavar="N",
                   help="synthetic customers to draw (default: %(default)s)")
    p.add_argument("--seed", type=int, default=0, help="random seed (default: %(default)s)")
    p.add_argument("--percentile", type=float, action="append", metavar="P",
                   help="percentile of the design-relevant customer, 0 < P <= 100 "
                        "(repeatable; default: 95)")
    p.add_argument("--bootstrap", type=int, default=2000, metavar="B",
                   help="bootstrap replicates per percentile, 0 for none (default: %(default)s)")
    p.add_argument("--confidence", type=float, default=0.95,
                   help="confidence level of the intervals (default: %(default)s)")
    p.add_argument("--load", action="append", metavar="LOAD",
                   help="load name (repeatable; default: every load with a matrix)")
    p.add_argument("--matrices", nargs="+", metavar="DIR_OR_FILE",
                   help="damage-matrix JSON files or folders instead of the stored matrices")
    p.add_argument("--statistic", choices=("median", "min", "max"), default="median",
                   help="which matrices score (default: %(default)s); files of other "
                        "statistics are skipped")
    p.add_argument("--per-1000-km", action="store_true",
                   help="scores per 1,000 km instead of per year")
    p.add_argument("--top-percent", type=float, default=5.0, metavar="T",
                   help="persona shares among the top T %% most damaging (default: 5)")
    p.add_argument("--compare-fleet", action="store_true",
                   help="rank the stored real customers with the same matrices (per 1,000 km) "
                        "and place them in the population")
    p.add_argument("--json", action="store_true",
                   help="print the motoprofile.population-report/1 JSON instead of a table")
    p.add_argument("--plot", metavar="FILE.png",
                   help="write a histogram of the scores per load (needs matplotlib)")
    p.add_argument("--quiet", action="store_true", help="no progress line")
    add_database_argument(p)
    return p


def _check(args: argparse.Namespace) -> list[float]:
    from fleet.errors import FleetConfigError

    if not 1 <= args.customers <= MAX_CUSTOMERS:
        raise FleetConfigError(f"--customers must be 1 .. {MAX_CUSTOMERS}, got {args.customers}")
    if args.seed < 0:
        raise FleetConfigError(f"--seed must be >= 0, got {args.seed}")
    if args.bootstrap < 0:
        raise FleetConfigError(f"--bootstrap must be >= 0 (0: no intervals), got {args.bootstrap}")
    if not 0.0 < args.confidence < 1.0:
        raise FleetConfigError(f"--confidence must be between 0 and 1, e.g. 0.95, got "
                               f"{args.confidence}")
    if not 0.0 < args.top_percent <= 100.0:
        raise FleetConfigError(f"--top-percent must be in (0, 100], got {args.top_percent}")
    percentiles = args.percentile or [95.0]
    bad = [p for p in percentiles if not 0.0 < p <= 100.0]
    if bad:
        raise FleetConfigError(f"--percentile must be in (0, 100], got {bad[0]:g}")
    return percentiles


def _progress(enabled: bool) -> Callable[[float], None]:
    """A one-line progress indication on stderr (100,000 customers take about a second)."""
    def show(fraction: float) -> None:
        if enabled:
            end = "\n" if fraction >= 1.0 else ""
            print(f"\rscoring synthetic customers: {100 * fraction:3.0f} %", end=end,
                  file=sys.stderr, flush=True)
    return show


def run(args: argparse.Namespace) -> int:
    from fleet.population.inputs import (
        fleet_scores,
        matrices_from_files,
        select_loads,
        stored_matrices,
    )
    from fleet.population.personas import load_personas
    from fleet.population.report import build_report, report_json, report_table
    from fleet.population.sampling import draw_population
    from fleet.population.scores import score_population
    from onboard.outfiles import print_json

    percentiles = _check(args)
    if args.plot:
        from fleet.population.plot import require_matplotlib

        require_matplotlib()
    personas = load_personas(args.personas)
    db = None
    if args.compare_fleet or not args.matrices:
        from fleet.cli._common import open_database

        db = open_database(args)
    try:
        if args.matrices or db is None:
            found = matrices_from_files(args.matrices or [], args.statistic)
        else:
            found = stored_matrices(db, args.statistic)
        chosen = select_loads(found, args.load)
        matrices = [m for m, _ in chosen]
        fleet = fleet_scores(db, matrices) if args.compare_fleet and db is not None else None
    finally:
        if db is not None:
            db.dispose()
    population = draw_population(personas, args.customers, args.seed)
    show = _progress(not args.quiet and sys.stderr.isatty() and args.customers >= 100_000)
    scores = score_population(population, matrices, progress=show)
    report = build_report(population, scores, chosen, percentiles, per_1000_km=args.per_1000_km,
                          replicates=args.bootstrap, confidence=args.confidence,
                          top_percent=args.top_percent, fleet=fleet)
    if args.plot:
        from fleet.population.plot import plot_population

        plot_population(args.plot, report, scores, fleet)
    if args.json:
        print_json(report_json(report))
    else:
        print(report_table(report))
        if args.plot:
            print(f"\nplot: {args.plot}")
    return 0
