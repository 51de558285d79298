"""``motoprofile fleet rank``: customers by damage score, as a table or JSON."""

from __future__ import annotations

import argparse

from fleet.cli._common import add_database_argument

DESCRIPTION = """\
Rank customers by total damage score d_tot(k) = sum n_ij(k) d_ij (thesis
Eq. 4.2 vertical, Eq. 5.6 lateral, the same product for longitudinal
matrices) with the newest matrix of each load's
--statistic series (median unless told otherwise; 'fleet matrices list'
shows the series). The design-relevant customer at --percentile is found by
the nearest-rank rule: ascending ordinal ceil(P/100 N). Seconds in null
cells (special and misuse load) are shown as uncovered, never as zero
damage (for longitudinal matrices also the riding of logs written before
motoprofile measured longitudinal acceleration). Every ranking names the
statistic and matrix version it used. --kind ranks every load with a stored
matrix of that kind.
"""

EPILOG = """\
examples:
  motoprofile fleet rank --load fz_front_n --percentile 95
  motoprofile fleet rank --kind lateral --top 5
  motoprofile fleet rank --load fz_front_n --load fz_rear_n --statistic max --json
"""


def add_parser(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    p = sub.add_parser("rank", help="rank customers by total damage score per load",
                       description=DESCRIPTION, epilog=EPILOG,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--load", action="append", default=[], metavar="LOAD",
                   help="load name (repeat for several)")
    p.add_argument("--kind", choices=("vertical", "lateral", "longitudinal"),
                   help="also rank every load with a stored matrix of this kind")
    p.add_argument("--percentile", type=float, default=95.0,
                   help="percentile of the design-relevant customer (default: %(default)s)")
    p.add_argument("--statistic", choices=("median", "min", "max"), default="median",
                   help="which matrix series of each load ranks (default: %(default)s)")
    p.add_argument("--per-1000-km", action="store_true",
                   help="divide each score by the customer's distance in 1,000 km")
    p.add_argument("--top", type=int, default=20, help="rows to show (default: %(default)s)")
    p.add_argument("--json", action="store_true", help="print the /v1/ranking JSON instead")
    add_database_argument(p)
    return p


def run(args: argparse.Namespace) -> int:
    from fleet.api.ranking import ranking_json
    from fleet.cli._common import open_database
    from fleet.errors import InvalidDocument
    from fleet.services.ranking import loads_of_kind, rank_customers
    from onboard.outfiles import print_json

    if not args.load and not args.kind:
        raise InvalidDocument("name a load (--load fz_front_n) or a kind (--kind lateral)")
    db = open_database(args)
    try:
        loads = [*args.load, *(loads_of_kind(db, args.kind, args.statistic) if args.kind
                               else [])]
        results = rank_customers(db, list(dict.fromkeys(loads)), args.percentile,
                                 statistic=args.statistic, per_1000_km=args.per_1000_km,
                                 limit=args.top)
    finally:
        db.dispose()
    if args.json:
        docs = [ranking_json(r) for r in results]
        print_json({**docs[0], "rankings": docs})
        return 0
    unit = " per 1000 km" if args.per_1000_km else ""
    for r in results:
        print(f"{r.load} ({r.kind}, matrix v{r.matrix_version}, {r.statistic}): "
              f"{r.customer_count} customers")
        print(f"  {'rank':>6}  {'vehicle_id':<28} {'damage score' + unit:>22} "
              f"{'uncovered s':>12} {'km':>10}")
        for c in r.customers:
            print(f"  {c.rank:>6}  {c.vehicle_id:<28} {c.damage_score:>22.6g} "
                  f"{c.uncovered_seconds:>12} {c.distance_m / 1000:>10.1f}")
        d = r.design_relevant
        if d is not None:
            print(f"  design-relevant at P{r.percentile:g}: {d.vehicle_id} (rank {d.rank}, "
                  f"score {d.damage_score:.6g})")
        print()
    return 0
