"""``motoprofile replay check-matrix``: matrix estimate over measured damage (Table 4.9)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

DESCRIPTION = """\
Check damage-score matrices against a ride with measured wheel loads (thesis
Table 4.9): for each load, the matrix estimate sum_ij n_ij d_ij over the
ride's class x speed histogram divided by the pseudo-damage of the measured
signal. A median quotient near 1 means the matrices put customers on the
right scale; min and max bracket it. Seconds in null cells (special and
misuse region) have no estimate and are reported.

LOADS.csv: a decoded-signal CSV with load columns (fz_front_n, ...), e.g.
from a wheel-force transducer or 'motoprofile replay simulate'.
--log: the classified log of the same ride ('motoprofile onboard classify'),
as the thesis did: the simulated ride classified back. A log and loads that
are not one ride are refused: the log must have been classified from
LOADS.csv itself (its log id comes from the file's sha256), or its duration
and distance must agree with the loads' (1 s or 0.5 %, 10 m or 1 %); and
where LOADS.ride.json (written by 'replay simulate') names the simulated
vehicle, the log must have been classified with that vehicle.
--matrices: a folder of damage-matrix files (each says its load and statistic;
'motoprofile replay damage-matrix' writes them).
"""

EPILOG = """\
example:
  motoprofile replay simulate out/seed-0/road.crg --speed out/seed-0/speed-expert.csv \\
      -o loads.csv
  motoprofile onboard classify loads.csv -o loads-ride.json
  motoprofile replay check-matrix loads.csv --log loads-ride.json --matrices matrices/
"""


def add_parser(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    p = sub.add_parser("check-matrix", help="matrix estimate vs measured damage (Table 4.9)",
                       description=DESCRIPTION, epilog=EPILOG,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("loads", metavar="LOADS.csv")
    p.add_argument("--log", required=True, metavar="RIDE.json", help="classified log")
    p.add_argument("--matrices", required=True, metavar="DIR", help="matrix folder")
    p.add_argument("--beta", type=float, default=5.0, help="damage exponent (default: 5)")
    p.add_argument("--json", action="store_true", help="print one JSON document on stdout")
    return p


def _read_matrices(folder: Path) -> dict[str, dict[str, Any]]:
    """``{load: {statistic: matrix}}`` of a folder (see
    :func:`replay.loads.validation.read_matrix_folder`, which does the work)."""
    from replay.loads.validation import read_matrix_folder

    return read_matrix_folder(folder)


def run(args: argparse.Namespace) -> int:
    from onboard.classified_log import read_classified_log
    from onboard.csvio import read_csv_columns
    from replay.loads.validation import matrix_quotients, read_matrix_folder
    from replay.ride_file import check_one_ride

    loads = read_csv_columns(args.loads)
    log = read_classified_log(args.log)
    ride = check_one_ride(args.loads, loads, log, Path(args.log).name)
    # On stderr, so that stdout stays the table (or the JSON) it always was.
    print(f"motoprofile: {'' if ride.vehicle_checked else 'warning: '}{ride.describe()}",
          file=sys.stderr)
    matrices = read_matrix_folder(Path(args.matrices), "vertical")
    checks = matrix_quotients(loads, log, matrices, beta=args.beta)
    if args.json:
        json.dump([{"load": c.load, "measured": c.measured, "estimate": c.estimate,
                    "quotient": c.quotient, "uncovered_s": c.uncovered_s,
                    "counted_s": c.counted_s, "uncovered_share": c.uncovered_share}
                   for c in checks], sys.stdout, indent=2)
        sys.stdout.write("\n")
        return 0
    print(f"{'load':>12} {'min':>7} {'median':>7} {'max':>7}  seconds counted / uncovered "
          "(share)")
    for c in checks:
        q = c.quotient
        print(f"{c.load:>12} " + " ".join(f"{q.get(k, float('nan')):>7.3f}"
                                          for k in ("min", "median", "max"))
              + f"  {c.counted_s:.0f} / {c.uncovered_s:.0f} ({100 * c.uncovered_share:.1f} %)")
    return 0
