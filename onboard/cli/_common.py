"""Argument helpers shared by the onboard commands (not a command itself)."""

from __future__ import annotations

import argparse
from datetime import UTC, datetime
from typing import TYPE_CHECKING, Any

from onboard.errors import ConfigError

if TYPE_CHECKING:
    from onboard.can.dbc import SignalMap
    from onboard.vehicle import Vehicle

__all__ = [
    "add_bus_arguments",
    "add_can_arguments",
    "add_vehicle_argument",
    "add_vehicle_id_argument",
    "check_vehicle_id",
    "load_can_arguments",
    "load_vehicle_argument",
    "parse_bus_options",
    "parse_utc",
]


def add_vehicle_argument(parser: argparse.ArgumentParser) -> None:
    """``--vehicle FILE``: the half-vehicle TOML (default: the shipped adventure bike)."""
    parser.add_argument(
        "--vehicle", metavar="FILE",
        help="vehicle TOML with a [vehicle] table of the half-vehicle parameters "
             "(thesis Table B.1, SI units in the key names); default: the shipped "
             "large adventure bike with rider (onboard/data/default_vehicle.toml)")


def load_vehicle_argument(args: argparse.Namespace) -> Vehicle:
    """The :class:`onboard.vehicle.Vehicle` that ``--vehicle`` names."""
    from onboard.vehicle import default_vehicle, load_vehicle

    return load_vehicle(args.vehicle) if args.vehicle else default_vehicle()


def add_vehicle_id_argument(parser: argparse.ArgumentParser) -> None:
    """``--vehicle-id ID``: the pseudonym stored in every log (see :func:`check_vehicle_id`)."""
    parser.add_argument(
        "--vehicle-id", default="unknown-vehicle", metavar="ID",
        help="pseudonymous id of the motorcycle stored in the log (default: %(default)s); "
             "the fleet groups logs by it: 1..200 characters, no '/', no control "
             "characters, not '.' or '..'")


def check_vehicle_id(vehicle_id: str) -> None:
    """Refuse an id the fleet would refuse, before any work (the fleet's own rule)."""
    from onboard.classified_log import vehicle_id_problem

    if why := vehicle_id_problem(vehicle_id):
        raise ConfigError(f"--vehicle-id {vehicle_id!r}: {why}")


def parse_utc(text: str) -> datetime:
    """An ISO 8601 time; one without a zone is taken as UTC."""
    try:
        t = datetime.fromisoformat(text.replace("Z", "+00:00"))
    except ValueError:
        raise ConfigError(
            f"--start-time {text!r} is not an ISO 8601 time (e.g. 2026-05-01T08:30:00Z)"
        ) from None
    return t if t.tzinfo else t.replace(tzinfo=UTC)


def add_can_arguments(parser: argparse.ArgumentParser) -> None:
    """``--dbc FILE --signals FILE --decoder numpy|cantools`` for commands that decode CAN."""
    parser.add_argument(
        "--dbc", metavar="FILE",
        help="DBC of the bus (default: the shipped demo bus, onboard/data/demo.dbc)")
    parser.add_argument(
        "--signals", metavar="FILE",
        help="signal map TOML: [signals.<quantity>] tables with message, signal, scale, "
             "offset (SI = decoded * scale + offset) and an optional [ignition] table "
             "(default: onboard/data/demo-signals.toml, which fits the demo DBC)")
    parser.add_argument(
        "--decoder", choices=("numpy", "cantools"), default="numpy",
        help="decoding path: vectorised numpy (default) or cantools per frame; "
             "both give identical values")


def load_can_arguments(args: argparse.Namespace) -> tuple[Any, SignalMap]:
    """The DBC (cantools database) and the signal map, checked against each other."""
    from onboard.can.dbc import DEMO_DBC, DEMO_SIGNAL_MAP, load_dbc, load_signal_map

    db = load_dbc(args.dbc or DEMO_DBC)
    return db, load_signal_map(args.signals or DEMO_SIGNAL_MAP, db)


def add_bus_arguments(parser: argparse.ArgumentParser, required: bool = False,
                      group: Any = None, default: str = "") -> None:
    """``--bus INTERFACE:CHANNEL`` (into ``group`` if given) and ``--bus-option KEY=VALUE``;
    ``default``: what an absent --bus means, for its help."""
    (group or parser).add_argument(
        "--bus", metavar="INTERFACE:CHANNEL", required=required,
        help="any python-can interface and channel, e.g. socketcan:can0, virtual:demo, "
             "udp_multicast:239.74.163.2, pcan:PCAN_USBBUS1" + (f"; {default}" if default
                                                                else ""))
    parser.add_argument(
        "--bus-option", metavar="KEY=VALUE", action="append", default=[],
        help="extra keyword for python-can's Bus (repeatable), e.g. bitrate=500000; "
             "loopback=true keeps udp_multicast on this machine's loopback interface")


def parse_bus_options(items: list[str]) -> dict[str, Any]:
    """``KEY=VALUE`` strings to keywords (ints, floats and true/false are converted)."""
    out: dict[str, Any] = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise ConfigError(f"--bus-option {item!r}: expected KEY=VALUE, e.g. bitrate=500000")
        low = value.lower()
        parsed: Any
        if low in ("true", "yes", "on"):
            parsed = True
        elif low in ("false", "no", "off"):
            parsed = False
        else:
            try:
                parsed = int(value, 0)
            except ValueError:
                try:
                    parsed = float(value)
                except ValueError:
                    parsed = value
        out[key.strip()] = parsed
    return out
