"""The single-file path of ``onboard classify``, shared by the command and its batch form.

:func:`classify_input` reads one input (a decoded-signal CSV or MF4, a CAN
log, a folder of ``.mcap`` recordings) into its rides' classified logs,
:func:`write_rides` writes them; :func:`check_rates` and
:func:`curve_config` refuse options before any work. ``onboard classify
FILE`` (:mod:`onboard.cli.classify`) and every file of a batch
(:mod:`onboard.cli.classify_batch`) run this same code, so a file gives the
same log either way; neither command module imports the other for it.

Not a command (its name starts with ``_``); imports the standard library
and :mod:`onboard` library modules (inside the functions, as command modules do).
"""

from __future__ import annotations

import argparse
import math
from datetime import datetime
from pathlib import Path
from typing import TYPE_CHECKING

from onboard.cli._common import load_can_arguments
from onboard.file_rides import file_digest, ride_digest, ride_start_times
from onboard.limits import MAX_FS_HZ, MAX_WINDOW_S

if TYPE_CHECKING:
    from onboard.can.files import CanRides
    from onboard.classified_log import ClassifiedLog
    from onboard.curves import CurveDetectorConfig
    from onboard.pipeline import RideSettings
    from onboard.vehicle import Vehicle

__all__ = ["check_rates", "classify_input", "curve_config", "input_kind", "write_rides"]


def classify_input(src: Path, args: argparse.Namespace, vehicle: Vehicle,
                   start: datetime | None) -> tuple[list[ClassifiedLog], list[str]]:
    """The rides of one input (a file, or a folder of .mcap recordings) and notes."""
    from onboard.errors import ConfigError
    from onboard.pipeline import RideSettings
    from onboard.roughness import RoughnessConfig

    settings = RideSettings(roughness=RoughnessConfig(window_s=args.window_s),
                            curves=curve_config(args, vehicle))
    notes: list[str] = []
    kind = input_kind(src, args.signals)
    if kind != "can" and args.channel is not None:
        raise ConfigError(f"--channel {args.channel}: {src} holds decoded signals, not the "
                          "frames of a bus; leave --channel out")
    if kind == "mf4":
        rides = _classify_mf4(src, args, vehicle, settings, start, notes)
    elif kind == "can":
        rides = _classify_can_log(src, args, vehicle, settings, start, notes)
    else:
        rides = _classify_csv(src, args, vehicle, settings, start, notes)
    for i, log in enumerate(rides):
        if not any(r.speed_mps is not None and r.speed_mps >= 2.5 for r in log.seconds):
            notes.append(("the ride" if len(rides) == 1 else f"ride {i + 1}")
                         + " never moves faster than 2.5 m/s: nothing to classify")
    return rides, notes


def write_rides(rides: list[ClassifiedLog], out: Path, inputs: list[Path],
                table: bool = False, plot: Path | None = None
                ) -> list[tuple[ClassifiedLog, Path, Path | None]]:
    """Write every ride's log atomically (several rides: numbered names); ``table``:
    also its per-second records as Parquet beside it (``.parquet`` for ``.json``);
    ``plot``: also its plot (numbered like the logs)."""
    return _write(rides, out, plot, inputs, table=table)


def input_kind(src: Path, signals: str | None) -> str:
    """How ``src`` is read: ``"can"`` (frames: a CAN log or a folder of recordings),
    ``"mf4"`` (decoded-signal MF4) or ``"csv"`` (decoded-signal CSV)."""
    from onboard.can.formats import is_can_log
    from onboard.compression import split_suffix
    from onboard.errors import ConfigError

    if src.is_dir():
        return "can"
    if split_suffix(src)[0] == ".mf4":
        from onboard.can.mf4 import is_bus_logging, is_channel_map

        if signals and is_channel_map(signals):
            return "mf4"
        if is_bus_logging(src):
            return "can"
        raise ConfigError(f"{src}: this MF4 holds decoded signals, not CAN frames; give "
                          "--signals with a channel map ([signals.speed_mps] channel = "
                          "\"<MF4 channel>\", scale, offset; see onboard classify --help)")
    return "can" if is_can_log(src) else "csv"


def curve_config(args: argparse.Namespace, vehicle: Vehicle) -> CurveDetectorConfig:
    import dataclasses

    from onboard.errors import ConfigError
    from onboard.pipeline import curve_config_for

    enter, leave = args.curve_enter_deg, args.curve_exit_deg
    if not (math.isfinite(enter) and math.isfinite(leave) and 0 < leave <= enter < 90):
        raise ConfigError(f"--curve-enter-deg {enter:g} / --curve-exit-deg {leave:g}: give "
                          "0 < exit <= enter < 90 degrees")
    return dataclasses.replace(curve_config_for(vehicle), enter_lean_rad=math.radians(enter),
                               exit_lean_rad=math.radians(leave))


def check_rates(args: argparse.Namespace) -> None:
    from onboard.errors import ConfigError

    fs = args.fs_hz
    if not (math.isfinite(fs) and 1 <= fs <= MAX_FS_HZ and fs == round(fs)):
        raise ConfigError(f"--fs-hz {fs:g}: give a whole number of samples per second, "
                          f"1..{MAX_FS_HZ:g} (a CAN bus carries at most ~8,000 frames/s)")
    for option, value in (("--max-gap-s", args.max_gap_s), ("--ride-gap-s", args.ride_gap_s)):
        if not (math.isfinite(value) and value > 0):
            raise ConfigError(f"{option} {value:g}: give a positive number of seconds")
    if not 1.0 <= args.window_s <= MAX_WINDOW_S:
        raise ConfigError(f"--window-s {args.window_s:g}: give 1..{MAX_WINDOW_S:g} s "
                          "(default 4 s)")
    if args.ride_gap_s < args.max_gap_s:
        raise ConfigError(f"--ride-gap-s {args.ride_gap_s:g} is shorter than --max-gap-s "
                          f"{args.max_gap_s:g}: a gap that ends a ride cannot be interpolated")


def _write(rides: list[ClassifiedLog], out: Path, plot: Path | None, inputs: list[Path],
           table: bool = False) -> list[tuple[ClassifiedLog, Path, Path | None]]:
    """Write every ride's log (and plot, and Parquet table) atomically; several rides get
    numbered names."""
    from onboard.classified_log import write_classified_log
    from onboard.outfiles import atomic_output, check_output, numbered_path

    written = []
    for i, log in enumerate(rides):
        path, png = out, plot
        if len(rides) > 1:
            path = check_output(numbered_path(out, i + 1), "-o", inputs)
            png = check_output(numbered_path(plot, i + 1), "--plot", inputs) if plot else None
        write_classified_log(path, log)
        if table:
            from onboard.tables import write_seconds_parquet

            write_seconds_parquet(check_output(path.with_suffix(".parquet"), "-o", inputs), log)
        if png is not None:
            from onboard.plots import plot_classified_log

            with atomic_output(png) as tmp:
                plot_classified_log(log, tmp)
        written.append((log, path, png))
    return written


def _classify_csv(src: Path, args: argparse.Namespace, vehicle: Vehicle,
                  settings: RideSettings, start: datetime | None,
                  notes: list[str]) -> list[ClassifiedLog]:
    from onboard.file_rides import classify_decoded_csv

    return classify_decoded_csv(src, vehicle, settings, fs_hz=args.fs_hz,
                                max_gap_s=args.max_gap_s, ride_gap_s=args.ride_gap_s,
                                vehicle_id=args.vehicle_id, start=start, notes=notes)


def _classify_can_log(src: Path, args: argparse.Namespace, vehicle: Vehicle,
                      settings: RideSettings, start: datetime | None,
                      notes: list[str]) -> list[ClassifiedLog]:
    from onboard.can.files import classify_can_files
    from onboard.can.session import RideSession
    from onboard.errors import InputError

    files = sorted(src.glob("*.mcap")) if src.is_dir() else [src]
    if not files:
        raise InputError(f"{src}: a directory with no .mcap recordings in it")
    db, smap = load_can_arguments(args)
    digest = file_digest(files)
    made: list[RideSession] = []

    def make_session() -> RideSession:
        session = RideSession(db, smap, vehicle, fs_hz=args.fs_hz, max_gap_s=args.max_gap_s,
                              vehicle_id=args.vehicle_id,
                              source_digest=ride_digest(digest, len(made)),
                              settings=settings, backend=args.decoder,
                              max_jump_s=args.ride_gap_s)
        made.append(session)
        return session

    result = classify_can_files(files, make_session, smap, db, ride_gap_s=args.ride_gap_s,
                                source=src, channel=args.channel)
    return _timed_rides(result, src, args, start, notes, digest)


def _classify_mf4(src: Path, args: argparse.Namespace, vehicle: Vehicle,
                  settings: RideSettings, start: datetime | None,
                  notes: list[str]) -> list[ClassifiedLog]:
    from onboard.can.files import classify_decoded_mf4
    from onboard.can.mf4 import load_channel_map
    from onboard.can.session import RideSession

    cmap = load_channel_map(args.signals)
    digest = file_digest([src])
    made: list[RideSession] = []

    def make_session() -> RideSession:
        session = RideSession(None, cmap, vehicle, fs_hz=args.fs_hz, max_gap_s=args.max_gap_s,
                              vehicle_id=args.vehicle_id,
                              source_digest=ride_digest(digest, len(made)),
                              settings=settings, max_jump_s=args.ride_gap_s)
        made.append(session)
        return session

    result = classify_decoded_mf4(src, cmap, make_session, ride_gap_s=args.ride_gap_s)
    return _timed_rides(result, src, args, start, notes, digest)


def _timed_rides(result: CanRides, src: Path, args: argparse.Namespace,
                 start: datetime | None, notes: list[str], digest: str) -> list[ClassifiedLog]:
    """The logs of ``result`` with their start times (given, from the bus clock, or the
    file's mtime) and the log ids that go with them."""
    notes.extend(result.notes)
    rides = result.rides
    last = rides[-1]
    t_end = last.ride_start_s + last.log.duration_s
    starts = ride_start_times(start, src, [r.ride_start_s for r in rides], t_end, notes)
    return [ride.log if t == ride.log.start_time else
            _with_start(ride.log, t, args.vehicle_id, ride_digest(digest, ride.index))
            for ride, t in zip(rides, starts, strict=True)]


def _with_start(log: ClassifiedLog, start: datetime, vehicle_id: str,
                digest: str) -> ClassifiedLog:
    """The same log with another start time (and the log id that goes with it)."""
    import dataclasses

    from onboard.classified_log import make_log_id

    return dataclasses.replace(log, start_time=start,
                               log_id=make_log_id(vehicle_id, start, digest))
