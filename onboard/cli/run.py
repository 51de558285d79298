"""``motoprofile onboard run``: classify live from a CAN bus, record MCAP, spool the logs."""

from __future__ import annotations

import argparse
import signal
import sys
import threading
from pathlib import Path
from typing import Any

from onboard.cli._common import (
    add_bus_arguments,
    add_can_arguments,
    add_vehicle_argument,
    add_vehicle_id_argument,
    check_vehicle_id,
    load_can_arguments,
    load_vehicle_argument,
    parse_bus_options,
)
from onboard.outfiles import print_json

DESCRIPTION = """\
Attach to a CAN bus through any python-can interface (--bus, or without it
python-can's own configuration as can.Bus() reads it: CAN_INTERFACE,
CAN_CHANNEL, CAN_BITRATE, ~/.canrc, ~/can.conf, /etc/can.conf, can.ini on
Windows; --bus-option keywords win over it), decode the frames with
--dbc and --signals, classify the road roughness (ISO 8608) and the curves
every second while riding, record everything to MCAP, and at the end of a
ride write the classified log into the spool directory, from where the
uploader sends it to the fleet service.

A ride ends when the map's ignition signal reads "off" (the demo map has
one), after --standstill-end-s below 2.5 m/s, or on Ctrl-C / SIGTERM. A ride
in which the bike never moved is not spooled. Without --once the loop then
waits for the next ride.

Reading is apart from processing: a reader thread puts frames into a
bounded queue (--max-queue) and never waits; frames that do not fit are
dropped and counted. A bus that fails is reopened with backoff, shown in the
status line (on stderr: bus state, frames/s, dropped and rejected frames,
speed, class, curve). A bus that can never open (no SocketCAN in this
kernel, no such interface or device, a missing driver, options the interface
refuses) is one line saying what to do, exit 2; one that is only not ready
yet (an interface that is down) is retried, and the status line shows each
attempt. A needed signal that never arrives is named after
--signal-timeout-s. The MCAP files in --record rotate by size and time and
are fsync'd every --flush-s, so a power cut loses at most a few seconds.

With --foxglove [PORT] the ride is served live over the Foxglove WebSocket
protocol: in Foxglove, open a connection to ws://<this unit>:PORT and plot
/signals.speed_mps, /signals.susp_front_m, /signals.lean_rad (one message
per sample), /classes.class (one per second), /curves and /gps on a map;
the topics and schemas are the MCAP recording's, so one layout serves both.

With --fleet URL --token-file F an uploader thread sends the spool to the
fleet service while riding (what `onboard upload` does: retries with
backoff, Retry-After, quarantine of refused logs), every --upload-poll-s and
right after each ride; at exit it tries once more for --upload-grace-s and
leaves what is not sent in the spool for the next run. Without --fleet the
logs wait in the spool for `onboard upload`.
"""

EPILOG = """\
examples:
  motoprofile onboard run --bus socketcan:can0 --dbc bike.dbc --signals bike-map.toml \\
      --vehicle bike.toml --vehicle-id bike-0042
  motoprofile onboard run --bus udp_multicast:239.74.163.2 --bus-option loopback=true --once
      # a simulated bike without hardware: then, in a second shell on this machine,
      # motoprofile onboard simulate --bus udp_multicast:239.74.163.2 --bus-option loopback=true
      # (python-can's virtual bus cannot do this: it joins buses inside one process only)
  motoprofile onboard run --bus socketcan:can0 --vehicle-id bike-0042 \
      --fleet https://fleet.example.com --token-file bike.token
"""


def add_parser(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    p = sub.add_parser("run", help="classify live from a CAN bus, record MCAP, spool logs",
                       description=DESCRIPTION, epilog=EPILOG,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    add_bus_arguments(p, default="default: python-can's own configuration (CAN_INTERFACE, "
                                  "CAN_CHANNEL, CAN_BITRATE, ~/.canrc, ...), as can.Bus() "
                                  "reads it")
    add_can_arguments(p)
    add_vehicle_argument(p)
    add_vehicle_id_argument(p)
    p.add_argument("--spool", metavar="DIR", default="spool",
                   help="spool directory for finished classified logs (default: %(default)s)")
    p.add_argument("--record", metavar="DIR", default="recordings",
                   help="directory of the MCAP recording (default: %(default)s)")
    p.add_argument("--no-record", action="store_true", help="do not record MCAP")
    p.add_argument("--mcap-max-mb", type=float, default=256.0,
                   help="rotate the MCAP file at this size, MiB (default: %(default)s)")
    p.add_argument("--mcap-max-s", type=float, default=3600.0,
                   help="rotate the MCAP file after this much bus time, s (default: %(default)s)")
    p.add_argument("--flush-s", type=float, default=2.0,
                   help="close the MCAP chunk and fsync this often, s (default: %(default)s)")
    p.add_argument("--standstill-end-s", type=float, default=300.0,
                   help="end a ride after this long below 2.5 m/s, s (default: %(default)s)")
    p.add_argument("--signal-timeout-s", type=float, default=10.0,
                   help="name a needed signal that has not arrived after this long, s "
                        "(default: %(default)s)")
    p.add_argument("--once", action="store_true", help="exit after the first ride")
    p.add_argument("--foxglove", nargs="?", type=int, const=8765, metavar="PORT",
                   help="serve the live signals (speed, travel, lean), classes, curves and "
                        "GPS over the Foxglove WebSocket protocol on PORT (default 8765): "
                        "in Foxglove, Open connection -> ws://<this unit>:PORT; the topics "
                        "are those of the MCAP recording (pip install "
                        "'motoprofile[foxglove]')")
    p.add_argument("--foxglove-host", default="0.0.0.0", metavar="HOST",
                   help="address the Foxglove server listens on (default: %(default)s, every "
                        "interface, so a laptop beside the bike connects; 127.0.0.1 keeps it "
                        "on this machine)")
    p.add_argument("--fleet", metavar="URL",
                   help="upload spooled logs to this fleet service while running")
    p.add_argument("--token-file", metavar="FILE",
                   help="vehicle token for --fleet (motoprofile fleet token create)")
    p.add_argument("--insecure-http", action="store_true",
                   help="allow a plain http:// --fleet on another machine (the token then "
                        "crosses the network unencrypted); by default only https:// or this "
                        "machine (localhost, 127.0.0.1, ::1)")
    p.add_argument("--upload-poll-s", type=float, default=30.0,
                   help="look for logs to upload this often, s (default: %(default)s)")
    p.add_argument("--upload-grace-s", type=float, default=15.0,
                   help="time for a last upload at exit, s (default: %(default)s)")
    p.add_argument("--only-mapped-ids", action="store_true",
                   help="receive only the messages the signal map needs (can_filters: in "
                        "the kernel on socketcan, in python-can elsewhere); the MCAP "
                        "recording then holds only those")
    p.add_argument("--max-queue", type=int, default=200_000,
                   help="frames the reader queue holds before dropping (default: %(default)s)")
    p.add_argument("--fs-hz", type=float, default=200.0,
                   help="resampling rate in Hz (default: %(default)s)")
    p.add_argument("--max-gap-s", type=float, default=0.1,
                   help="longest interpolated gap between samples, s (default: %(default)s)")
    p.add_argument("--window-s", type=float, default=4.0,
                   help="roughness analysis window, s (default: %(default)s)")
    p.add_argument("--status-interval-s", type=float, default=1.0,
                   help="status line period, s (default: %(default)s)")
    p.add_argument("--quiet", action="store_true", help="no status line")
    p.add_argument("--json", action="store_true",
                   help="print a JSON summary on stdout at exit")
    return p


def _check_folders(args: argparse.Namespace) -> None:
    """--spool and --record are folders (made if missing), never existing files."""
    from onboard.errors import ConfigError

    for option, folder in (("--spool", args.spool),
                           ("--record", None if args.no_record else args.record)):
        if folder is not None and Path(folder).exists() and not Path(folder).is_dir():
            raise ConfigError(f"{option} {folder}: is a file; give a folder (it is created "
                              "if missing)")


def run(args: argparse.Namespace) -> int:
    from onboard.can.bus import (
        TRY_WITHOUT_HARDWARE,
        bus_from_config,
        can_filters_for,
        open_bus,
        parse_bus_spec,
    )
    from onboard.can.bus_reader import BusReader
    from onboard.can.mcap_format import McapRecorder
    from onboard.can.runner import LiveRunner
    from onboard.can.session import RideSession
    from onboard.errors import ConfigError
    from onboard.pipeline import RideSettings
    from onboard.roughness import RoughnessConfig
    from onboard.spool import Spool
    from onboard.uploader import BackgroundUploader, check_fleet_url, read_token_file

    options = parse_bus_options(args.bus_option)
    if args.bus is None:  # python-can's own configuration, as can.Bus() reads it
        args.bus, configured = bus_from_config(options)
        options = {**configured, **options}
    interface, _ = parse_bus_spec(args.bus)
    check_vehicle_id(args.vehicle_id)
    _check_folders(args)
    # Every argument is checked before anything starts (recorder, bus, signal
    # handlers, uploader thread): a refusal leaves nothing to undo.
    if args.max_queue < 1:
        raise ConfigError("--max-queue must be at least 1")
    if (args.fleet is None) != (args.token_file is None):
        raise ConfigError("--fleet and --token-file go together: the fleet needs the "
                          "vehicle's token (motoprofile fleet token create --scope vehicle)")
    token = read_token_file(args.token_file) if args.token_file else None
    if args.fleet:
        check_fleet_url(args.fleet, args.insecure_http)
    db, smap = load_can_arguments(args)
    if args.only_mapped_ids:
        options.setdefault("can_filters", can_filters_for(db, smap))
    vehicle = load_vehicle_argument(args)
    settings = RideSettings(roughness=RoughnessConfig(window_s=args.window_s))
    spool = Spool(args.spool)
    recorder = None if args.no_record else McapRecorder(
        args.record, max_bytes=int(args.mcap_max_mb * 2**20), max_s=args.mcap_max_s,
        flush_s=args.flush_s)

    def make_session(listeners: Any) -> RideSession:
        return RideSession(db, smap, vehicle, fs_hz=args.fs_hz, max_gap_s=args.max_gap_s,
                           vehicle_id=args.vehicle_id, settings=settings, backend=args.decoder,
                           listeners=listeners, standstill_end_s=args.standstill_end_s)

    tty = sys.stderr.isatty()

    def status(line: str) -> None:
        if args.quiet:
            return
        sys.stderr.write(("\r" + line + "\x1b[K") if tty else (line + "\n"))
        sys.stderr.flush()

    def notice(msg: str) -> None:
        sys.stderr.write(("\n" if tty and not args.quiet else "") + f"motoprofile: {msg}\n")
        sys.stderr.flush()

    import can

    try:
        # A bus that can never open (no SocketCAN, no such device, no driver)
        # is a ConfigError here: one line, exit 2, before anything starts.
        first: list[Any] = [open_bus(args.bus, options)]
    except (OSError, can.CanError) as exc:
        # Not there yet: the reader keeps trying with backoff; say so once.
        notice(f"cannot open {args.bus} yet ({exc}); retrying with backoff (the status "
               "line shows each attempt)")
        first = []

    view = None
    if args.foxglove is not None:
        from onboard.can.foxglove_view import FoxgloveView

        try:
            view = FoxgloveView(args.foxglove, host=args.foxglove_host)
        except ConfigError:
            for bus in first:
                bus.shutdown()
            raise
        notice(f"Foxglove live view: ws://{args.foxglove_host}:{view.port} (Foxglove: Open "
               "connection -> Foxglove WebSocket)")

    stop = threading.Event()

    def on_signal(signum: int, _frame: Any) -> None:
        stop.set()

    old = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}

    uploader = None
    if args.fleet and token:
        uploader = BackgroundUploader(spool, args.fleet, token, poll_s=args.upload_poll_s,
                                      notice=notice, insecure_http=args.insecure_http).start()

    def open_fn() -> Any:
        return first.pop() if first else open_bus(args.bus, options)

    reader = BusReader(open_fn, max_queue=args.max_queue).start()
    try:
        hint = (" python-can's virtual bus only joins buses inside one process: onboard "
                "simulate in another shell cannot reach it; use "
                f"{TRY_WITHOUT_HARDWARE} on both" if interface == "virtual" else "")
        runner = LiveRunner(reader, make_session, spool=spool, recorder=recorder,
                            silent_hint=hint,
                            once=args.once, signal_timeout_s=args.signal_timeout_s,
                            status=status, notice=notice,
                            status_interval_s=args.status_interval_s,
                            on_spooled=None if uploader is None else lambda _p: uploader.wake(),
                            listeners=[view] if view is not None else [])
        result = runner.run(stop)
    finally:
        reader.stop()
        if view is not None:
            view.stop()
        left = uploader.stop(args.upload_grace_s) if uploader else None
        for s, h in old.items():
            signal.signal(s, h)
    files = [str(f) for f in recorder.files] if recorder else []
    if args.json:
        print_json({
            "bus": args.bus, "frames": result.frames, "dropped": result.dropped,
            "kernel_dropped": reader.kernel_dropped, "error_frames": reader.error_frames,
            "reconnects": reader.reconnects, "spooled": [str(p) for p in result.spooled],
            "log_ids": [log.log_id for log in result.logs], "end_reasons": result.end_reasons,
            "rides_without_motion": result.rides_without_motion, "recordings": files,
            "foxglove": None if view is None else {"host": args.foxglove_host,
                                                   "port": view.port},
            "upload": None if uploader is None else {
                "fleet": args.fleet, "uploaded": uploader.uploaded,
                "already_stored": uploader.already_stored,
                "quarantined": [{"log_id": i, "reason": r} for i, r in uploader.quarantined],
                "left_in_spool": left, "error": uploader.error}})
    else:
        if tty and not args.quiet:
            sys.stderr.write("\n")
        print(f"{result.frames} frames, {result.dropped} dropped; spooled "
              f"{len(result.spooled)} log(s) in {Path(args.spool)}"
              + (f"; recorded {len(files)} MCAP file(s) in {args.record}" if files else ""))
        if uploader is not None:
            print(f"uploaded {len(uploader.uploaded)} log(s) to {args.fleet}, "
                  f"{len(uploader.already_stored)} already stored, "
                  f"{len(uploader.quarantined)} quarantined, {left} left in the spool"
                  + (f" ({uploader.error})" if uploader.error else ""))
    sys.stdout.flush()
    return 0
