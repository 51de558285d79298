"""``motoprofile onboard simulate``: a synthetic ride as CAN frames, to a file or a bus."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

from onboard.cli._common import (
    add_bus_arguments,
    add_vehicle_argument,
    load_vehicle_argument,
    parse_bus_options,
    parse_utc,
)
from onboard.errors import ConfigError
from onboard.outfiles import print_json

if TYPE_CHECKING:
    from onboard.can.frames import FrameBatch
    from onboard.simulation.ride import Leg

DESCRIPTION = """\
Play a simulated motorcycle ride as CAN frames of the shipped demo DBC
(onboard/data/demo.dbc): ISO 8608 road segments, curves with lean, a speed
profile with acceleration and braking, and the half-vehicle's suspension
response (thesis Appendix B model), sampled like real sensors. The ride
starts and ends at standstill; afterwards the ECU reports "ignition off"
for a second (the end-of-ride signal of the demo map).

Write it to a CAN log (--out ride.blf; .asc .blf .log .trc .csv .mf4 through
python-can's writers, .mcap as a motoprofile recording), or send it on a bus,
in real time or --speed-factor times faster:
- to onboard run in another process on this machine: --bus
  udp_multicast:239.74.163.2 --bus-option loopback=true on both sides
  (loopback keeps every packet on this machine: the loopback interface, TTL 0);
- to a SocketCAN interface: --bus socketcan:vcan0 (or can0);
- to any other python-can interface. python-can's virtual bus joins buses
  inside one process only, so simulate refuses it when nothing in its own
  process listens.
Frames carry the simulated bus time; interfaces that stamp frames on
reception (udp_multicast, socketcan) see the wall clock instead, so play in
real time (the default) there when the receiver classifies.

The road is given as legs LENGTH_M:CLASS:SPEED_MPS[:CURVE_RADIUS_M]
(default: a B road with curves, a D stretch and a C road with tight curves).
In a curve of radius R at speed v the rider leans atan(v^2 / (g R)): 10 m/s
on 40 m is 14 deg. onboard classify counts a curve from 10 deg of lean (its
--curve-enter-deg, a choice of motoprofile: the thesis names no number), so a
leg that leans less (8 m/s on 60 m: 6 deg) has bends but no curves.
"""

EPILOG = """\
examples:
  motoprofile onboard simulate --out ride.blf --decoded-csv ride.csv
      # the default ride (143 s) as a CAN log and its signals: classify gives B, C, D, 3 curves
  motoprofile onboard simulate --leg 500:C:12 --leg 800:E:10:40 --seed 3 --out rough.mcap
      # a C road, then an E road with 40 m curves: classify gives C, E and curves
  motoprofile onboard simulate --bus udp_multicast:239.74.163.2 --bus-option loopback=true
      # to onboard run in another shell, started first with the same two options
"""

_DEFAULT_LEGS = ("800:B:22:250", "500:D:11", "600:C:14:90")
_LOG_SUFFIXES = (".asc", ".blf", ".log", ".trc", ".csv", ".mf4", ".mcap")


def add_parser(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    p = sub.add_parser("simulate", help="play a synthetic ride as CAN frames (file or bus)",
                       description=DESCRIPTION, epilog=EPILOG,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    dest = p.add_mutually_exclusive_group(required=True)
    dest.add_argument("--out", metavar="FILE",
                      help="write a CAN log (.asc .blf .log .trc .csv .mf4 or .mcap)")
    add_bus_arguments(p, group=dest)
    p.add_argument("--leg", action="append", metavar="LENGTH_M:CLASS:SPEED_MPS[:RADIUS_M]",
                   help="a stretch of road (repeatable; default: "
                        + " ".join(_DEFAULT_LEGS) + ")")
    p.add_argument("--seed", type=int, default=0, help="road and noise seed (default: 0)")
    p.add_argument("--repeat", type=int, default=1, metavar="N",
                   help="play the ride N times, one after the other (default: 1)")
    p.add_argument("--start-time", metavar="ISO8601",
                   help="bus time of the first frame (default: now)")
    p.add_argument("--speed-factor", type=float, default=1.0, metavar="F",
                   help="on a bus: play F times faster than real time (default: 1)")
    p.add_argument("--decoded-csv", metavar="FILE",
                   help="also write the ride's signals as a decoded-signal CSV "
                        "(t_s from 0), the reference for classify")
    add_vehicle_argument(p)
    p.add_argument("--json", action="store_true", help="print a JSON summary on stdout")
    return p


def parse_legs(items: list[str] | None) -> list[Leg]:
    """``LENGTH_M:CLASS:SPEED_MPS[:RADIUS_M]`` strings to legs."""
    from onboard.simulation.ride import Leg

    legs = []
    for item in items or _DEFAULT_LEGS:
        parts = item.split(":")
        try:
            if len(parts) not in (3, 4):
                raise ValueError
            length, cls, speed = float(parts[0]), parts[1].upper(), float(parts[2])
            radius = float(parts[3]) if len(parts) == 4 else None
        except ValueError:
            raise ConfigError(f"--leg {item!r}: expected LENGTH_M:CLASS:SPEED_MPS[:RADIUS_M],"
                              " e.g. 500:C:12 or 800:B:20:150") from None
        if cls not in tuple("ABCDEFGH") or length <= 0 or not 0 < speed <= 60:
            raise ConfigError(f"--leg {item!r}: class A..H, length > 0 m, speed 0..60 m/s")
        legs.append(Leg(length, cls, speed, curve_radius_m=radius))
    return legs


def _frames(args: argparse.Namespace, start_s: float) -> tuple[FrameBatch, Any]:
    from onboard.can.dbc import DEMO_DBC, load_dbc
    from onboard.can.frames import concat_batches
    from onboard.can.synth import ride_frames
    from onboard.simulation.ride import scenario_ride

    if args.repeat < 1:
        raise ConfigError("--repeat must be at least 1")
    db = load_dbc(DEMO_DBC)
    ride = scenario_ride(load_vehicle_argument(args), parse_legs(args.leg), seed=args.seed)
    parts = []
    t = start_s
    for _ in range(args.repeat):
        parts.append(ride_frames(ride, db, start_s=t))
        t = float(parts[-1].t_s[-1]) + 1.0
    return concat_batches(parts), ride


def write_log(path: Path, batch: FrameBatch) -> None:
    """Write frames with python-can's writer for the suffix, or as a motoprofile MCAP.

    Atomically: an interrupted write leaves no half log at ``path``.
    """
    from onboard.outfiles import atomic_output

    with atomic_output(path) as tmp:
        _write_log(tmp, path, batch)


def _write_log(tmp: Path, path: Path, batch: FrameBatch) -> None:
    import can

    from onboard.can.frames import messages_from_frames

    if path.suffix.lower() == ".mcap":
        from onboard.can.mcap_format import McapRecorder

        rec = McapRecorder(path=tmp)
        rec.on_frames(batch)
        rec.stop()
        return
    try:
        writer = can.Logger(str(tmp))
    except ValueError as exc:
        raise ConfigError(f"--out {path}: {exc}; use .asc .blf .log .trc .csv .mf4 or .mcap"
                          ) from None
    except ImportError as exc:
        raise ConfigError(f"--out {path}: needs an optional package ({exc}); "
                          "pip install 'motoprofile[mf4]'") from None
    try:
        for msg in messages_from_frames(batch, channel=0):
            writer.on_message_received(msg)
    finally:
        writer.stop()


def _check_outputs(args: argparse.Namespace) -> None:
    """Refuse unwritable --out / --decoded-csv before simulating anything."""
    from onboard.outfiles import check_output

    if args.out:
        check_output(args.out, "--out")
        if Path(args.out).suffix.lower() not in _LOG_SUFFIXES:
            raise ConfigError(f"--out {args.out}: unknown CAN log format; use "
                              + " ".join(_LOG_SUFFIXES))
    if args.decoded_csv:
        check_output(args.decoded_csv, "--decoded-csv", [], [("--out", args.out)])


def run(args: argparse.Namespace) -> int:
    _check_outputs(args)
    start_s = parse_utc(args.start_time).timestamp() if args.start_time else time.time()
    batch, ride = _frames(args, start_s)
    if args.decoded_csv:
        from onboard.outfiles import atomic_output
        from onboard.signals import write_decoded_csv

        with atomic_output(Path(args.decoded_csv)) as tmp:
            write_decoded_csv(tmp, ride.signals())
    summary: dict[str, Any] = {"frames": len(batch),
                               "duration_s": float(batch.t_s[-1] - batch.t_s[0]),
                               "start_time_s": start_s, "repeat": args.repeat,
                               "decoded_csv": args.decoded_csv}
    if args.out:
        write_log(Path(args.out), batch)
        summary["output"] = args.out
    else:
        from onboard.can.play import play_on_bus

        summary["sent"] = play_on_bus(args.bus, parse_bus_options(args.bus_option), batch,
                                      args.speed_factor)
        summary["bus"] = args.bus
    if args.json:
        print_json(summary)
    else:
        where = summary.get("output") or summary["bus"]
        print(f"simulated {summary['duration_s']:.0f} s ride x{args.repeat}: "
              f"{summary['frames']} frames -> {where}")
    sys.stdout.flush()
    return 0
