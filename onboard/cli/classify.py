"""``motoprofile onboard classify``: a decoded-signal CSV or a CAN log in, a classified log out.

The arguments, the checks before any work and what is printed; one input is
read and written by :mod:`onboard.cli._classify` (the code every file of a
batch runs too), several by :mod:`onboard.cli.classify_batch`.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

from onboard.cli._classify import check_rates, classify_input, write_rides
from onboard.cli._common import (
    add_can_arguments,
    add_vehicle_argument,
    add_vehicle_id_argument,
    check_vehicle_id,
    load_vehicle_argument,
    parse_utc,
)
from onboard.limits import (
    CLASSIFY_WINDOW_S,
    CURVE_ENTER_DEG,
    CURVE_EXIT_DEG,
    MAX_FS_HZ,
    RIDE_GAP_S,
)
from onboard.outfiles import print_json

if TYPE_CHECKING:
    from onboard.classified_log import ClassifiedLog

DESCRIPTION = """\
Classify a ride: the ISO 8608 road roughness class (A..H) of every second,
the curves, and the class x speed and curvature x speed histograms, written as
a classified log (JSON, schema motoprofile.classified-log/1) that the fleet
service accepts.

INPUT is either a decoded-signal CSV with the header
    t_s,speed_mps,susp_front_m,susp_rear_m,lean_rad
(optional columns lat_deg, lon_deg, fx_front_n, fz_front_n, fx_rear_n,
fz_rear_n are carried along). Suspension is compression in metres (positive =
wheel towards the body), lean in radians (positive = right), speed in m/s.
Timestamps need not be regular; they are resampled to --fs-hz.

Time: t_s is seconds from the start of the ride, or Unix time. Unix time in
milliseconds, microseconds or nanoseconds is recognised when the median t_s
is a date of 2000..2100 in that unit (the ranges of s, ms, us and ns are a
factor 1000 apart, so they cannot be confused) and converted; relative times in ms or us
cannot be told from seconds and are refused when rows then come less than
once a second. A t_s beyond 2100 (4.1e9 s) is refused, naming the row.

Or INPUT is a CAN log: .asc (absolute time stamps), .blf, candump .log,
.trc, python-can's .csv (told apart by its header "timestamp,arbitration_id,
..."), .mf4 bus logging (pip install 'motoprofile[mf4]'), or a motoprofile
.mcap recording (a directory of .mcap files is read in name order). Frames
are decoded with --dbc and mapped to the quantities above with --signals (a
TOML signal map: quantity -> DBC message and signal, scale, offset); both
default to the shipped demo bus. A log with several buses: --channel N
reads one (BLF, ASC, TRC: 1 = CAN 1; MF4: its BusChannel; candump: the
interface name, e.g. can1).

Or INPUT is an MF4 of decoded signals (CANape, INCA, a data logger): then
--signals is a channel map naming MF4 channels,
    [signals.speed_mps]
    channel = "VehSpd"
    scale = 0.2777777778   # SI = value * scale + offset
    unit = "km/h"          # optional: the unit the channel must carry
and where the file states a channel's unit it must fit the scale (km/h needs
0.27777...). Channels at different rates are resampled like CAN signals.

Every input may be compressed (.gz .bz2 .xz .zst after its own suffix):
it is read as a stream, never unpacked to disk. Unknown ids, error frames, wrong DLCs and values
outside the DBC range are counted in the log; a damaged or truncated file is
read up to the damage and the loss is reported.

Rides: no data for longer than --ride-gap-s (forwards, or the clock set back
by more) ends a ride, and the next one gets its own log: -o OUT.json then
writes OUT.ride-1.json, OUT.ride-2.json, ... (one ride: OUT.json itself). A
single time stamp that jumps that far and back is a clock glitch: dropped and
counted as time_jump. A stretch with fewer rows (frames) than seconds is not
a ride and is skipped with a note. Memory follows the data, not the time
between rides.

How it works (thesis Appendix B): for every second a --window-s window of
front and rear travel is turned into a PSD, divided by |H|^2 of the
half-vehicle model at the window's mean speed, mapped to spatial frequency,
smoothed in ISO octave bands and compared with the class lines. A second that
cannot be classified gets class null and a reason: standstill, gap, edge
(start/end of the ride), acceleration, too_few_bands. Bad samples are
rejected and counted in the log, never guessed.

Curves (thesis Section 4.2.3): where the lean reaches --curve-enter-deg for at
least 2 s, until it falls below --curve-exit-deg. The thesis gives no number
for this threshold, only its purpose (parking and overtaking are no curves):
the default 10 deg is motoprofile's choice: tan(10 deg) = 0.18 g of lateral
acceleration, where a 3.5 m lane change in 4 s peaks at 0.1 g (half a cosine:
(pi/4 s)^2 x 1.75 m = 1.1 m/s^2); a steady curve leans
atan(v^2 / (g R)), e.g. 10 m/s on a 40 m radius: 14 deg, 8 m/s on 60 m: 6 deg
(no curve at the default).

Outputs are checked before anything is read (the folder must exist, the
input is never overwritten) and written through a temporary file, so an
interrupted run leaves no half file.

Archives: several INPUTs, a glob ('logs/**/*.mf4') or a folder with -o
naming a folder classify a batch: every file alone (the same log as
classifying it alone), folders walked for log suffixes (also compressed),
outputs mirroring the input tree in OUTDIR (bike-7/0501.blf.gz ->
OUTDIR/bike-7/0501.blf.gz.classified.json); a folder of onboard run's
rotated .mcap files is one recording (rec -> rec.recording.classified.json).
--executor local:N runs N worker processes (each holds one file at a time),
dask://HOST:PORT a Dask cluster whose workers see the same paths. A progress line with the time
still to go goes to stderr, a summary (files, hours, km, rejected frames,
every failure with its reason) to stdout. OUTDIR/.motoprofile-batch.json
keeps the state: a second run skips every file already done (known by its
content and the options, so a moved file is still done, an edited one is
not) and retries the failed ones. A file whose worker crashed (killed for
memory, say) is tried once more, alone, before it is listed; the others go
on. With --fleet URL --token-file F every new log that moves goes to
the spool OUTDIR/spool and is uploaded by the uploader of onboard run
(what is left there: onboard upload --spool OUTDIR/spool). One --signals
serves the whole batch: classify CAN logs and decoded MF4s in two runs.
Exit 0: every file done; 1: some failed (listed); 2: the command cannot run.
"""

EPILOG = """\
examples:
  (ride.csv and ride.blf from: motoprofile onboard simulate --out ride.blf --decoded-csv ride.csv)
  motoprofile onboard classify ride.csv -o ride.json
      # ride.json: classes B, C, D and 3 curves, a start time from the file's time
  motoprofile onboard classify ride.csv --vehicle bike.toml --vehicle-id bike-0042 \\
      --start-time 2026-05-01T08:30:00Z -o ride.json --plot ride.png
      # the same log for bike-0042 starting at that time, and ride.png
  motoprofile onboard classify ride.csv --json
      # no file named: ride.classified.json, and its summary as JSON on stdout
  motoprofile onboard classify ride.blf --dbc bike.dbc --signals bike-map.toml -o ride.json
      # the same classes from the CAN log (any DBC with a signal map that fits it)
  motoprofile onboard classify recording/ride-20260501T083000Z-0001.mcap
      # an onboard run recording: writes recording/ride-20260501T083000Z-0001.classified.json
  motoprofile onboard classify ride.blf ride.csv -o logs --executor local:2
      # a batch: logs/ride.blf.classified.json and logs/ride.csv.classified.json, a summary
"""


def add_parser(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    p = sub.add_parser("classify", help="classify a ride's road roughness and curves",
                       description=DESCRIPTION, epilog=EPILOG,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("input", metavar="INPUT", nargs="+",
                   help="decoded-signal CSV or MF4, or CAN log (.asc .blf .log .trc .csv .mf4 "
                        ".mcap), each optionally .gz .bz2 .xz .zst; several, folders or "
                        "globs: a batch (see 'Archives' above)")
    p.add_argument("-o", "--output", metavar="OUT.json|OUTDIR",
                   help="where to write the classified log (default: INPUT with the "
                        "suffix .classified.json); the folder must exist. Several rides "
                        "in INPUT: OUT.ride-1.json, OUT.ride-2.json, ... A batch: the "
                        "output folder (made if missing, its parent must exist)")
    add_vehicle_argument(p)
    add_can_arguments(p)
    p.add_argument("--channel", metavar="N",
                   help="read only this bus of a multi-bus CAN log: BLF, ASC, TRC 1 = CAN 1; "
                        "MF4 its BusChannel; candump the interface name (can1)")
    add_vehicle_id_argument(p)
    p.add_argument("--start-time", metavar="ISO8601",
                   help="UTC time of the first sample; default: t_s itself when it "
                        "is Unix time (a date of 2000..2100), else the file's modification "
                        "time minus the time from the first to the last sample")
    p.add_argument("--fs-hz", type=float, default=200.0,
                   help="resampling rate in Hz, whole samples per second, at most "
                        f"{MAX_FS_HZ:g} (default: %(default)s)")
    p.add_argument("--max-gap-s", type=float, default=0.1,
                   help="longest gap between samples that is interpolated; longer "
                        "gaps stay gaps (default: %(default)s s)")
    p.add_argument("--ride-gap-s", type=float, default=RIDE_GAP_S,
                   help="no data for longer than this ends a ride and the next sample "
                        "starts a new one, each with its own log (default: %(default)s s)")
    p.add_argument("--window-s", type=float, default=CLASSIFY_WINDOW_S,
                   help="analysis window centred on each second, in s; longer "
                        "resolves lower spatial frequencies, shorter follows class "
                        "changes faster (default: %(default)s)")
    p.add_argument("--curve-enter-deg", type=float, default=CURVE_ENTER_DEG, metavar="DEG",
                   help="lean a curve must reach, deg (default: %(default)s; motoprofile's "
                        "choice, see above)")
    p.add_argument("--curve-exit-deg", type=float, default=CURVE_EXIT_DEG, metavar="DEG",
                   help="lean below which a curve ends, deg, at most --curve-enter-deg "
                        "(default: %(default)s)")
    p.add_argument("--plot", metavar="PNG",
                   help="also draw speed coloured by class and both histograms "
                        "(needs matplotlib: pip install 'motoprofile[plot]'); several "
                        "rides: PNG.ride-1.png, ...")
    p.add_argument("--json", action="store_true",
                   help="print a JSON summary on stdout instead of text")
    p.add_argument("--format", choices=("json", "parquet"), default="json",
                   help="json: the classified log only (default); parquet: also its "
                        "per-second records as OUT.parquet beside OUT.json, one row a "
                        "second, for pandas and polars (pip install 'motoprofile[parquet]')")
    b = p.add_argument_group("archives (a batch: several INPUTs, a folder or a glob, -o OUTDIR)")
    b.add_argument("--executor", metavar="SPEC",
                   help="where the files are classified: local:N (N worker processes; "
                        "default local:1, which keeps a crash in one file away from the "
                        "batch), serial (in this process) or dask://HOST:PORT (a Dask "
                        "scheduler whose workers see the same paths)")
    b.add_argument("--fleet", metavar="URL",
                   help="upload every new log to this fleet service, through a spool in "
                        "OUTDIR/spool and the uploader of onboard run")
    b.add_argument("--token-file", metavar="FILE",
                   help="vehicle token for --fleet (motoprofile fleet token create)")
    b.add_argument("--insecure-http", action="store_true",
                   help="allow a plain http:// --fleet on another machine")
    b.add_argument("--quiet", action="store_true", help="no progress line on stderr")
    return p


def run(args: argparse.Namespace) -> int:
    from onboard.errors import InputError
    from onboard.outfiles import check_output

    if is_batch(args):
        from onboard.cli.classify_batch import run_batch_command

        return run_batch_command(args)
    # Everything that can be refused is refused before the (slow) imports and reading.
    src = Path(args.input[0])
    if not src.exists():
        raise InputError(f"{src}: no such file")
    check_vehicle_id(args.vehicle_id)
    check_rates(args)
    out = check_output(args.output or src.with_suffix(".classified.json"), "-o", [src])
    plot = (check_output(args.plot, "--plot", [src], [("-o", out)]) if args.plot else None)
    if args.format == "parquet":
        from onboard.tables import pyarrow_or_error

        pyarrow_or_error("--format parquet")
        check_output(out.with_suffix(".parquet"), "-o", [src], [("-o", out)])
    start = parse_utc(args.start_time) if args.start_time else None

    from onboard.classified_log import summarise

    vehicle = load_vehicle_argument(args)
    rides, notes = classify_input(src, args, vehicle, start)
    written = write_rides(rides, out, [src], table=args.format == "parquet", plot=plot)
    if args.json:
        docs = [summary_json(log, path, png, [], table=args.format == "parquet")
                for log, path, png in written]
        doc = {**docs[0], "notes": notes, "rides": docs}
        print_json(doc)
    else:
        for i, (log, _, _) in enumerate(written):
            if len(written) > 1:
                print(f"ride {i + 1} of {len(written)}:")
            print(summarise(log))
        for note in notes:
            print(f"note: {note}")
        tables = [path.with_suffix(".parquet") for _, path, _ in written
                  if args.format == "parquet"]
        files = [str(p) for _, path, png in written for p in (path, png) if p] + [
            str(t) for t in tables]
        print("wrote " + (" and ".join(files) if len(files) <= 2 else ", ".join(files)))
    sys.stdout.flush()
    return 0


def is_batch(args: argparse.Namespace) -> bool:
    """Whether the command line asks for a batch: several INPUTs, a glob, a folder with
    -o naming a folder, or a batch option (--executor, --fleet)."""
    if len(args.input) > 1 or args.executor or args.fleet or args.token_file:
        return True
    src = Path(args.input[0])
    if not src.exists() and any(c in args.input[0] for c in "*?["):
        return True
    out = args.output
    return src.is_dir() and out is not None and (Path(out).is_dir() or out.endswith("/"))


def summary_json(log: ClassifiedLog, out: Path, plot: Path | None,
                 notes: list[str], table: bool = False) -> dict[str, Any]:
    """The ``--json`` summary of one ride: where its log is and its headline numbers."""
    from collections import Counter

    classes = Counter(r.road_class for r in log.seconds if r.road_class)
    return {
        "output": str(out),
        "plot": str(plot) if plot else None,
        "table": str(out.with_suffix(".parquet")) if table else None,
        "log_id": log.log_id,
        "vehicle_id": log.vehicle_id,
        "start_time": log.start_time.isoformat().replace("+00:00", "Z"),
        "duration_s": log.duration_s,
        "distance_m": log.distance_m,
        "seconds": len(log.seconds),
        "classified_seconds": dict(sorted(classes.items())),
        "unclassified_seconds": log.unclassified_seconds,
        "curves": len(log.curves),
        "rejected_frames": dict(log.rejected_frames),
        "notes": notes,
    }
