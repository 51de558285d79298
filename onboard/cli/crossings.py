"""``motoprofile onboard crossings``: level crossings (DIN 45667) of one CSV column."""

from __future__ import annotations

import argparse
import sys

from onboard.cli.rainflow import about_column, read_columns
from onboard.outfiles import print_json

__all__ = ["add_parser", "run"]

_HELP = """\
how the count works:
  N levels at the class mid-points over the column's range,
  L_k = min + (max - min) (k + 0.5) / N for k = 0 .. N-1 (in the column's
  unit). Between two successive rows an up-crossing of L is counted where
  x[i] < L <= x[i+1], a down-crossing where x[i] >= L > x[i+1] (DIN 45667,
  level crossing counting). Up- and down-crossings of a level differ by at
  most one. The level-crossing diagram is the level over its up-crossings.

examples:
  motoprofile onboard crossings loads.csv --signal fz_front_n --levels 64 --json
  motoprofile onboard crossings loads.csv --signal fz_front_n -o crossings.png
"""


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Register ``crossings``."""
    p = subparsers.add_parser(
        "crossings",
        help="level crossings (DIN 45667) of one load column",
        description=(
            "Count how often one column of a CSV file crosses each of N levels upwards\n"
            "(and downwards): the level-crossing count of DIN 45667, the input of a\n"
            "level-crossing diagram."
        ),
        epilog=_HELP,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("input", metavar="INPUT.csv", help="CSV file with a header row")
    p.add_argument("--signal", required=True, metavar="COLUMN",
                   help="column to count, e.g. fz_front_n (a force in N)")
    p.add_argument("--levels", type=int, default=64, metavar="N",
                   help="number of levels over the column's range (default: 64)")
    p.add_argument("--nan", choices=("raise", "omit"), default="raise",
                   help="empty or NaN cells: stop with an error (raise, default) or leave "
                        "them out (omit)")
    p.add_argument("-o", "--output", metavar="F.png",
                   help="also draw the level-crossing diagram (needs matplotlib)")
    p.add_argument("--json", action="store_true",
                   help='print one JSON document: {"signal", "levels", "up_crossings", '
                        '"down_crossings", "n_samples"}')
    return p


def run(args: argparse.Namespace) -> int:
    """Count and print."""
    from onboard.durability import column_unit, level_crossings
    from onboard.errors import ConfigError

    if args.levels < 1:
        raise ConfigError(f"--levels must be >= 1, not {args.levels}")
    if args.output and not args.output.lower().endswith(".png"):
        raise ConfigError(f"-o {args.output}: the diagram is written as a .png file")
    if args.output:
        from onboard.outfiles import check_output

        check_output(args.output, "-o", [args.input])
    x = read_columns(args.input, [args.signal])[args.signal]
    with about_column(args.input, args.signal):
        r = level_crossings(x, args.levels, nan_policy=args.nan)
    unit = column_unit(args.signal)
    if args.output:
        from onboard.outfiles import atomic_output
        from onboard.plots import plot_level_crossings

        with atomic_output(args.output) as tmp:
            plot_level_crossings(r, tmp, signal=args.signal, unit=unit)
    if args.json:
        print_json({"signal": args.signal, "levels": r.levels.tolist(),
                    "up_crossings": r.up.tolist(), "down_crossings": r.down.tolist(),
                    "n_samples": r.n_samples})
        return 0
    out = sys.stdout
    u = f" {unit}" if unit else ""
    out.write(f"{args.input}: column {args.signal}, {r.n_samples} samples, "
              f"{len(r.levels)} levels from {r.levels[0]:.6g} to {r.levels[-1]:.6g}{u}\n")
    out.write(f"up-crossings in all: {int(r.up.sum())}, most at one level: "
              f"{int(r.up.max())} (level {r.levels[int(r.up.argmax())]:.6g}{u})\n\n")
    out.write(f"{'level' + u:>14} {'up':>10} {'down':>10}\n")
    for lv, up, down in zip(r.levels[::-1].tolist(), r.up[::-1].tolist(),
                            r.down[::-1].tolist(), strict=True):
        out.write(f"{lv:14.6g} {up:10d} {down:10d}\n")
    if args.output:
        out.write(f"\nwrote {args.output}\n")
    return 0
