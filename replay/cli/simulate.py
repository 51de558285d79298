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
    import numpy as np

    from onboard.csvio import read_csv_columns, write_csv_columns
    from replay.crg import read_crg
    from replay.loads import load_model, simulate_loads
    from replay.opencrg import ridden_profile_m
    from replay.ride_file import sha256_file, write_ride_file

    fmt = args.format or ("parquet" if str(args.output).lower().endswith(".parquet")
                          else "csv")
    if fmt == "parquet":
        from onboard.tables import pyarrow_or_error

        pyarrow_or_error("--format parquet")
    road = read_crg(args.road)
    v_line, z = ridden_profile_m(road, args.road)
    curvature = np.nan_to_num(road.curvature_1pm)
    speed = read_csv_columns(args.speed, required=["t_s", "s_m", "speed_mps"],
                             only=["t_s", "s_m", "speed_mps"])
    model = load_model(args.vehicle)
    # The rear wheel starts at the road's start and the front one a wheelbase
    # ahead, so the last wheelbase of a profile as long as the road cannot be
    # ridden: the model ends the ride where the front wheel reaches the end
    # (by its own integration of the speed, not by the CSV's s_m).
    result = simulate_loads(model, road.u_m, z, speed["t_s"], speed["speed_mps"],
                            curvature_1pm=curvature, out_fs_hz=args.fs_hz, until_road_end=True)
    cols = dict(result.columns)
    cols["s_m"] = cols["s_m"] + float(speed["s_m"][0])
    if fmt == "parquet":
        from onboard.tables import write_parquet_columns

        write_parquet_columns(args.output, cols, {"schema": "motoprofile.loads/1",
                                                  "fs_hz": f"{result.fs_hz:g}"})
    else:
        write_csv_columns(args.output, cols)
    ride_file = write_ride_file(
        args.output, cols,
        road={"file": str(args.road), "sha256": sha256_file(args.road),
              "length_m": road.length_m, "long_section_v_m": v_line,
              "comment": road.comment.strip().splitlines()[0] if road.comment.strip() else ""},
        speed_profile=args.speed,
        vehicle={"name": model.vehicle.name, "fingerprint": model.vehicle.fingerprint(),
                 "file": str(args.vehicle) if args.vehicle else None},
        fs_hz=result.fs_hz, stopped_at_road_end=result.stopped_at_road_end)
    duration = float(result.t_s[-1])
    rest_m = float(speed["s_m"][-1] - cols["s_m"][-1]) if result.stopped_at_road_end else 0.0
    rest_s = (float(speed["t_s"][-1] - speed["t_s"][0]) - duration
              if result.stopped_at_road_end else 0.0)
    if args.json:
        doc = {"output": str(args.output), "ride_file": str(ride_file),
               **json.loads(ride_file.read_text(encoding="utf-8")),
               "max_load_n": {k: float(cols[k].max()) for k in
                              ("fz_front_n", "fz_rear_n", "fs_front_n", "fs_rear_n")},
               "lift_off_s": {"front": result.lift_off_s[0], "rear": result.lift_off_s[1]},
               "not_ridden_m": max(rest_m, 0.0), "not_ridden_s": max(rest_s, 0.0)}
        json.dump(doc, sys.stdout, indent=2, allow_nan=False)
        sys.stdout.write("\n")
        return 0
    note = ""
    if result.stopped_at_road_end:
        note = (f" (the speed profile's last {max(rest_m, 0.0):.1f} m "
                f"({max(rest_s, 0.0):.2f} s) are not ridden: the front wheel starts a "
                "wheelbase ahead of the rear and the ride ends where it reaches the road's end)")
    print(f"{duration:.1f} s simulated on {road.length_m:.0f} m of road "
          f"(long section v = {v_line:.2f} m): max F_z front "
          f"{cols['fz_front_n'].max():.0f} N, rear {cols['fz_rear_n'].max():.0f} N; "
          f"front tyre off the road {result.lift_off_s[0]:.2f} s, rear "
          f"{result.lift_off_s[1]:.2f} s -> {args.output} (ride identity: {ride_file.name})"
          f"{note}")
    return 0
