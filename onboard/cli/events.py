"""``motoprofile onboard events``: special and misuse events of one load column."""

from __future__ import annotations

import argparse
import math
import sys

from onboard.cli.rainflow import add_counting_options, json_number, read_columns
from onboard.outfiles import print_json

__all__ = ["add_parser", "run"]

_EPILOG = """\
what is an event (thesis Section 2.2.1):
  special event  over-proportional damage on a short stretch: the damage ratio
                 r_e = d_e / l_e (pseudo-damage per metre, Eq. 2.5) reaches
                 --r-e-special
  misuse event   the load exceeds a permissible value: the largest absolute
                 load reaches --misuse-load (without it, nothing is misuse)

how they are found:
  1. r_e and the largest load of every --window seconds (1 s, as the thesis);
     windows slower than --min-speed are standstill and get no r_e
  2. windows at or above a threshold are flagged; runs of them are segments
  3. in each segment the event window holds 2.5 % to 97.5 % of its cumulative
     damage (Section 2.4.3), at least --min-window seconds long
  4. the event's r_e is the damage in that window over the distance ridden

units: r_e in (load unit)^beta per metre, loads in the column's unit, times in
s from the first row's time, distances in m.

Without --r-e-special the threshold is --r-e-factor (default 10) times the
median window r_e of the same file: a screening value, not a design limit.

example:
  motoprofile onboard events loads.csv --signal fz_front_n --misuse-load 12000 --json
"""


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Register ``events``."""
    p = subparsers.add_parser(
        "events",
        help="list special and misuse events of a load column with their damage ratio",
        description=(
            "Find special and misuse events in a load time function (a CSV with time,\n"
            "speed or distance, and the load) and list them with their window, distance,\n"
            "damage ratio r_e, largest load and category."
        ),
        epilog=_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("input", metavar="INPUT.csv", help="CSV file with a header row")
    p.add_argument("--signal", required=True, metavar="COLUMN", help="load column, e.g. fz_front_n")
    p.add_argument("--time-column", default="t_s", metavar="COLUMN",
                   help="time in s, strictly increasing (default: t_s)")
    p.add_argument("--speed-column", default=None, metavar="COLUMN",
                   help="speed in m/s (default: speed_mps unless --distance-column is given)")
    p.add_argument("--distance-column", default=None, metavar="COLUMN",
                   help="running distance in m, instead of a speed")
    p.add_argument("--window", type=float, default=1.0, metavar="S",
                   help="window length for r_e, s (default: 1)")
    p.add_argument("--r-e-special", type=float, default=None, metavar="R",
                   help="service/special threshold on r_e, (load unit)^beta per metre")
    p.add_argument("--r-e-factor", type=float, default=10.0, metavar="F",
                   help="without --r-e-special: F times the median window r_e (default: 10)")
    p.add_argument("--misuse-load", type=float, default=None, metavar="L",
                   help="special/misuse threshold on the largest absolute load, load unit")
    p.add_argument("--min-window", type=float, default=0.2, metavar="S",
                   help="shortest event window, s (default: 0.2)")
    p.add_argument("--min-speed", type=float, default=0.5, metavar="V",
                   help="windows with a lower mean speed are standstill, m/s (default: 0.5)")
    add_counting_options(p)
    p.add_argument(
        "--json",
        action="store_true",
        help='print one JSON document: {"signal", "beta", "residue_method", "window_s", '
        '"r_e_special", "r_e_special_source", "load_misuse", "n_windows", "events": '
        '[{"category", "t_start_s", "t_stop_s", "i_start", "i_stop", "distance_m", '
        '"damage", "r_e", "max_load"}]}',
    )
    return p


def run(args: argparse.Namespace) -> int:
    """Find and print the events."""
    from onboard.durability import damage_ratio_windows, find_events, service_r_e_threshold
    from onboard.errors import InputError

    if args.speed_column and args.distance_column:
        raise InputError("give --speed-column or --distance-column, not both")
    motion = args.distance_column or args.speed_column or "speed_mps"
    cols = read_columns(args.input, [args.signal, args.time_column, motion])
    kw = {"distance_m" if args.distance_column else "speed_mps": cols[motion]}
    load, t = cols[args.signal], cols[args.time_column]
    common = dict(window_s=args.window, beta=args.beta, residue=args.residue,
                  hysteresis=args.hysteresis, min_speed_mps=args.min_speed,
                  nan_policy=args.nan)
    if args.r_e_special is not None:
        threshold, source = args.r_e_special, "given"
    else:
        windows = damage_ratio_windows(load, t, **kw, **common)
        threshold = service_r_e_threshold(windows, args.r_e_factor)
        source = f"{args.r_e_factor:g} x median window r_e"
        if not math.isfinite(threshold) or threshold <= 0:
            raise InputError(
                f"{args.input}: no moving window with damage to derive a threshold from; "
                "give --r-e-special"
            )
    table = find_events(load, t, r_e_special=threshold, load_misuse=args.misuse_load,
                        min_window_s=args.min_window, **kw, **common)
    t0 = float(t[0])
    if args.json:
        doc = {
            "signal": args.signal,
            "beta": args.beta,
            "residue_method": args.residue,
            "window_s": args.window,
            "r_e_special": threshold,
            "r_e_special_source": source,
            "load_misuse": args.misuse_load,
            "n_windows": len(table.windows),
            "events": [
                {
                    "category": e.category,
                    "t_start_s": e.t_start_s - t0,
                    "t_stop_s": e.t_stop_s - t0,
                    "i_start": e.start,
                    "i_stop": e.stop,
                    "distance_m": e.distance_m,
                    "damage": e.damage,
                    "r_e": json_number(e.r_e),
                    "max_load": json_number(e.max_load),
                }
                for e in table.events
            ],
        }
        print_json(doc)
        return 0
    out = sys.stdout
    mis = "none" if args.misuse_load is None else f"{args.misuse_load:g}"
    out.write(
        f"{args.input}: column {args.signal}, {len(table.windows)} windows of {args.window:g} s\n"
        f"special if r_e >= {threshold:.6g} ({source}); misuse if |load| >= {mis}\n"
    )
    if not table.events:
        out.write("no events\n")
        return 0
    out.write(
        f"\n{'category':<8} {'t_start_s':>10} {'t_stop_s':>10} {'distance_m':>11} "
        f"{'damage':>12} {'r_e':>12} {'max_load':>12}\n"
    )
    for e in table.events:
        out.write(
            f"{e.category:<8} {e.t_start_s - t0:10.3f} {e.t_stop_s - t0:10.3f} "
            f"{e.distance_m:11.2f} {e.damage:12.6g} {e.r_e:12.6g} {e.max_load:12.6g}\n"
        )
    return 0
