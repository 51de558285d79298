"""``motoprofile replay simulate``: wheel loads from a virtual track and a speed profile."""

from __future__ import annotations

import argparse
import json
import sys

DESCRIPTION = """\
Simulate wheel-load time functions with motoprofile's built-in reduced
vehicle model: the half-vehicle of the classifier (thesis Appendix B) with
gravity, tyre lift-off, table-driven dampers, the tyre footprint and
longitudinal load transfer from the speed profile (see the module
replay.loads.model for what is and is not modelled).

ROAD is an OpenCRG file (for example replay's seed-<k>/road.crg); the
centre line (v = 0, or the long section nearest to it) is ridden. --speed is
a speed-profile CSV with at least t_s,s_m,speed_mps (replay's
speed-<rider>.csv). The rear wheel starts at the road's start and the front
wheel a wheelbase ahead; the ride ends with the speed profile or where the
front wheel reaches the road's end, whichever comes first (the distance is
the speed integrated by the model; the CSV's s_m only sets where the output's
s_m starts). The output CSV has the decoded-signal columns
t_s,speed_mps,susp_front_m,susp_rear_m,lean_rad,fx_front_n,fz_front_n,
fx_rear_n,fz_rear_n plus the suspension forces fs_front_n,fs_rear_n and
s_m, so every onboard command reads it (e.g. 'motoprofile onboard damage').
Beside it, LOADS.ride.json (motoprofile.simulated-ride/1) names the ride:
the CSV's sha256, duration and distance, the road and speed profile (with
their sha256) and the vehicle's fingerprint, so that 'replay check-matrix'
can refuse a classified log of another ride or vehicle. With --format parquet
(or -o LOADS.parquet) the same columns are written as Parquet (float64,
for pandas.read_parquet and polars.read_parquet; the onboard commands read
the CSV).

Vehicle file: the [vehicle] table, optionally [damper.front] and
[damper.rear] with velocity_mps = [...] and force_n = [...] (compression
positive), and [loads] with brake_front_share (default 0.7), step_s
(default 0.001) and contact_length_m (default 0.1).
"""

EPILOG = """\
example:
  motoprofile replay simulate out/seed-1/road.crg --speed out/seed-1/speed-expert.csv \\
      -o loads.csv
  motoprofile onboard damage loads.csv
  motoprofile onboard classify loads.csv -o loads-ride.json   # the ride classified back
  motoprofile replay check-matrix loads.csv --log loads-ride.json --matrices matrices/
"""


def add_parser(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    p = sub.add_parser("simulate", help="wheel loads of a track with the built-in model",
                       description=DESCRIPTION, epilog=EPILOG,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("road", metavar="ROAD.crg", help="OpenCRG road")
    p.add_argument("--speed", required=True, metavar="SPEED.csv",
                   help="speed profile CSV with t_s,s_m,speed_mps (curvature_1pm optional)")
    p.add_argument("--vehicle", metavar="FILE",
                   help="vehicle TOML (default: the shipped adventure bike)")
    p.add_argument("-o", "--output", required=True, metavar="LOADS.csv",
                   help="output table (CSV, or Parquet with --format parquet)")
    p.add_argument("--format", choices=("csv", "parquet"),
                   help="csv, or parquet (the same columns as float64, for pandas and "
                        "polars; pip install 'motoprofile[parquet]'); default: parquet when "
                        "-o ends in .parquet, else csv")
    p.add_argument("--fs-hz", type=float, default=1000.0,
                   help="output rate in Hz; must divide the integration rate "
                        "(default: %(default)s)")
    p.add_argument("--json", action="store_true",
                   help="print one JSON document on stdout: the ride identity of "
                        "LOADS.ride.json with the output's path, peak loads and lift-off")
    return p


def run(args: argparse.Namespace) -> int:
    from replay.track_loads import simulate_track

    loads = simulate_track(args.road, args.speed, args.output, vehicle=args.vehicle,
                           fs_hz=args.fs_hz, fmt=args.format)
    if args.json:
        json.dump(loads.to_json(), sys.stdout, indent=2, allow_nan=False)
        sys.stdout.write("\n")
        return 0
    print(loads.summary())
    return 0
