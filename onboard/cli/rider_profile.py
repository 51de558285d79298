"""``motoprofile onboard rider-profile``: classified logs in, a rider TOML for replay out."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from onboard.outfiles import print_json

__all__ = ["add_parser", "run"]

DESCRIPTION = """\
Derive a rider from classified logs (thesis Section 4.4: "substituting the
thresholds based on collected data") and write it as the rider TOML that
'motoprofile replay track --rider FILE' reads. Several LOGS are pooled.

From the per-second records (mean speed, road class, mean curvature in
curves, which the classifier takes from lean and speed):
  lateral_g   the --quantile of a_lat = v^2 c over the curve seconds
              (g_th of Eq. 4.12: the curve speed is sqrt(g_th g / c))
  friction_g  the --quantile of sqrt(a_lon^2 + a_lat^2) over the gg points:
              the radius of the gg circle (Eq. 4.13), at least lateral_g,
              at most 1
  accel_g     the --quantile of the accelerations (brake_g: decelerations),
  brake_g     written only when more than --cap-margin below the circle
  speed_mps   per road class A..H: the --speed-quantile of the speed of the
              straight seconds (outside curves) of that class, for classes
              with at least --min-seconds of them; the others are left out
              and replay gives them the speed of the next smoother class
              (without A data, A takes the highest class speed: a warning)

a_lon is the change of mean speed from one second to the next. That
difference averages the acceleration over 2 s, so a 1-s braking reads 50-75 %
of its peak; on straights, each short acceleration or braking is therefore
fitted with one constant acceleration (see onboard/rider_profile.py). Points
below --floor-g in their direction (cruising) do not count.
"""

EPILOG = """\
examples:
  motoprofile onboard rider-profile ride1.json ride2.json -o rider.toml
  motoprofile onboard rider-profile logs/*.json --name commuter --quantile 0.95 \\
      -o commuter.toml --plot commuter-gg.png
  motoprofile onboard rider-profile logs/*.json --json     # numbers and counts
  motoprofile replay track --profile profile.json --rider rider.toml -o track/
"""


def add_parser(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Register ``rider-profile``."""
    p = sub.add_parser("rider-profile",
                       help="derive a rider (gg limits, speed per class) for replay from logs",
                       description=DESCRIPTION, epilog=EPILOG,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("logs", nargs="+", metavar="LOG",
                   help="classified log (JSON, motoprofile.classified-log/1)")
    p.add_argument("-o", "--output", metavar="RIDER.toml",
                   help="where to write the rider TOML (default: print it on stdout)")
    p.add_argument("--name", metavar="NAME",
                   help="rider name: letters, digits, '-', '_' (default: the vehicle id "
                        "when all logs share one, else 'derived')")
    p.add_argument("--quantile", type=float, default=0.99, metavar="Q",
                   help="quantile of the gg points and curve seconds, 0.5..1 "
                        "(default: %(default)s)")
    p.add_argument("--speed-quantile", type=float, default=0.95, metavar="Q",
                   help="quantile of the straight seconds' speed per class, 0.5..1 "
                        "(default: %(default)s)")
    p.add_argument("--min-seconds", type=int, default=30, metavar="N",
                   help="straight seconds a class needs to get a speed (default: %(default)s)")
    p.add_argument("--floor-g", type=float, default=0.05, metavar="G",
                   help="gg points below this, in g, do not count (default: %(default)s)")
    p.add_argument("--cap-margin", type=float, default=0.1, metavar="F",
                   help="write accel_g/brake_g only when more than this fraction below "
                        "friction_g (default: %(default)s)")
    p.add_argument("--plot", metavar="PNG",
                   help="also draw the gg points with the fitted circle (needs matplotlib: "
                        "pip install 'motoprofile[plot]')")
    p.add_argument("--json", action="store_true",
                   help="print one JSON document: the derived numbers, the raw quantiles, the "
                        "seconds and points used, the warnings, the TOML text and the files")
    return p


def run(args: argparse.Namespace) -> int:
    """Read the logs, derive, write."""
    from onboard.classified_log import read_classified_log
    from onboard.iso8608 import CLASSES
    from onboard.outfiles import atomic_output, atomic_write_bytes, check_output
    from onboard.rider_profile import (
        ProfileSettings,
        check_name,
        plot_gg,
        rider_profile_from_logs,
        rider_toml,
    )

    inputs = [Path(p) for p in args.logs]
    out = check_output(args.output, "-o", inputs) if args.output else None
    png = (check_output(args.plot, "--plot", inputs, [("-o", out)]) if args.plot else None)
    settings = ProfileSettings(quantile=args.quantile, speed_quantile=args.speed_quantile,
                               min_seconds=args.min_seconds, floor_g=args.floor_g,
                               cap_margin=args.cap_margin)
    if args.name is not None:
        check_name(args.name)
    logs = [read_classified_log(path) for path in args.logs]
    profile = rider_profile_from_logs(logs, settings, args.name)
    text = rider_toml(profile)
    if out is not None:
        atomic_write_bytes(out, text.encode("utf-8"))
    plot = None
    if png is not None:
        with atomic_output(png) as tmp:
            plot_gg(profile, tmp)
        plot = png
    if args.json:
        doc = profile.to_json()
        doc.update({"output": str(out) if out else None, "plot": str(plot) if plot else None,
                    "toml": text})
        print_json(doc)
    elif out is None:
        sys.stdout.write(text)
        for w in profile.warnings:
            print(f"warning: {w}", file=sys.stderr)
    else:
        sp = ", ".join(f"{c} {profile.speed_mps[c]:.1f}" for c in CLASSES
                       if c in profile.speed_mps)
        caps = "".join(f", {k} {v:.3f}" for k, v in (("accel_g", profile.accel_g),
                                                      ("brake_g", profile.brake_g)) if v)
        plural = "" if len(logs) == 1 else "s"
        print(f"rider {profile.name} from {len(logs)} log{plural}: lateral_g "
              f"{profile.lateral_g:.3f}, friction_g {profile.friction_g:.3f}{caps}; speed_mps {sp}")
        for w in profile.warnings:
            print(f"warning: {w}")
        print(f"wrote {out}" + (f" and {plot}" if plot else ""))
    sys.stdout.flush()
    return 0
