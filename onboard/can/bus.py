"""Opening a live CAN bus: any python-can interface, from ``--bus`` or python-can's configuration.

:func:`open_bus` opens ``INTERFACE:CHANNEL`` (``socketcan:can0``,
``virtual:demo``, ``udp_multicast:239.74.163.2``, ``pcan:PCAN_USBBUS1``, ...)
with extra python-can keywords. ``loopback=True`` on ``udp_multicast`` (IPv4
groups) joins and sends on 127.0.0.1 only, so tests and demos never put a
packet on a real network. It tells a bus that cannot be opened for good (no
SocketCAN in the kernel, no such device, a missing driver:
:class:`onboard.errors.ConfigError`, one line saying what to do) from one
that cannot be opened yet (``OSError``, ``can.CanError``: the caller
retries, as :class:`onboard.can.bus_reader.BusReader` does).

On ``socketcan`` the bus is python-can's SocketcanBus with three additions
(:class:`onboard.can.pycan_adapter.SocketcanRxBus`, where python-can's
internals are as that adapter was checked against): a large kernel receive
buffer (``rcvbuf_bytes``, default
:data:`onboard.can.pycan_adapter.DEFAULT_RCVBUF_BYTES`; the kernel's default
holds only a few hundred frames), the kernel's count of frames it dropped
because that buffer was full (``SO_RXQ_OVFL``,
:attr:`SocketcanRxBus.kernel_dropped`), and a refusal to open an interface
that is down, so that the reader waits with backoff until ``ip link set
can0 up``. :func:`can_filters_for` gives the ``can_filters`` (applied in the
kernel on socketcan) that pass exactly the messages a signal map needs.

:func:`af_can_available` tells whether this kernel has SocketCAN (tests skip
with its reason where it does not).

Without ``--bus``, :func:`bus_from_config` takes python-can's own
configuration as ``can.Bus()`` does (``CAN_INTERFACE``, ``CAN_CHANNEL``,
``CAN_BITRATE``, the files ``~/can.conf``, ``/etc/can.conf``, ``~/.can``,
``~/.canrc``, and ``can.ini`` on Windows; ``can.util.load_config``).

Only public python-can API is used here; the two overrides of python-can's
internals live in :mod:`onboard.can.pycan_adapter`.

Imports the standard library, python-can, :mod:`onboard.errors` and
:mod:`onboard.can` modules above it (pycan_adapter, quiet).
"""

from __future__ import annotations

import errno
import socket
from typing import Any

import can

from onboard.can.pycan_adapter import loopback_multicast_bus, socketcan_bus
from onboard.can.quiet import capture_can_logs
from onboard.errors import ConfigError, excerpt

__all__ = [
    "TRY_WITHOUT_HARDWARE",
    "af_can_available",
    "bus_from_config",
    "can_filters_for",
    "open_bus",
    "parse_bus_spec",
]


def can_filters_for(db: Any, smap: Any) -> list[dict[str, Any]]:
    """python-can ``can_filters`` that pass exactly the messages ``smap`` needs.

    ``db``: the cantools database; ``smap``: a :class:`onboard.can.dbc.SignalMap`.
    Each filter matches one id exactly, standard and extended ids apart
    (``extended`` makes the kernel compare the EFF flag too).
    """
    out = []
    for name in smap.wanted():
        msg = db.get_message_by_name(name)
        ext = bool(msg.is_extended_frame)
        out.append({"can_id": int(msg.frame_id), "can_mask": 0x1FFFFFFF if ext else 0x7FF,
                    "extended": ext})
    return out


def parse_bus_spec(spec: str) -> tuple[str, str | None]:
    """``"interface:channel"`` -> (interface, channel); the channel may be empty."""
    interface, _, channel = spec.partition(":")
    if not interface:
        raise ConfigError(f"--bus {spec!r}: expected INTERFACE:CHANNEL, e.g. socketcan:can0 "
                          "or virtual:demo")
    if interface not in can.VALID_INTERFACES:
        raise ConfigError(f"--bus {spec!r}: unknown python-can interface {interface!r}; known: "
                          f"{', '.join(sorted(can.VALID_INTERFACES))}")
    return interface, channel or None


def bus_from_config(options: dict[str, Any] | None = None) -> tuple[str, dict[str, Any]]:
    """The bus python-can's own configuration names, as ``can.Bus()`` reads it:
    ``("INTERFACE:CHANNEL", the other keywords)``; ``options`` (``--bus-option``)
    win over the configuration's.

    Raises :class:`ConfigError` when nothing names an interface, or the
    configuration names one python-can does not know.
    """
    given = dict(options or {})
    given.pop("loopback", None)
    nothing = ConfigError("no --bus and no bus in python-can's configuration: give --bus "
                          "INTERFACE:CHANNEL (e.g. socketcan:can0), or set CAN_INTERFACE and "
                          "CAN_CHANNEL (or interface/channel in ~/.canrc [default])")
    try:
        config = dict(can.util.load_config(config=given))
    except (can.CanInterfaceNotImplementedError, ValueError) as exc:
        # python-can refuses "no interface" the way it refuses an unknown one.
        named = (can.rc.get("interface") or can.util.load_environment_config().get("interface")
                 or can.util.load_file_config().get("interface"))
        if not named:
            raise nothing from None
        raise ConfigError(f"python-can's configuration (CAN_INTERFACE, ~/.canrc, ...) names "
                          f"the interface {named!r}: {excerpt(str(exc), 160)}; known: "
                          f"{', '.join(sorted(can.VALID_INTERFACES))}; fix it or give --bus "
                          "INTERFACE:CHANNEL") from None
    interface = config.pop("interface", None)
    channel = config.pop("channel", None)
    if not interface:
        raise nothing
    spec = f"{interface}:{'' if channel is None else channel}"
    parse_bus_spec(spec)
    rest = {k: v for k, v in config.items() if k not in given}
    return spec, rest


def af_can_available() -> tuple[bool, str]:
    """(True, "") if a raw CAN socket can be opened, else (False, why not)."""
    family = getattr(socket, "AF_CAN", None)
    if family is None:
        return False, "this Python has no socket.AF_CAN (not Linux?)"
    try:
        s = socket.socket(family, socket.SOCK_RAW, getattr(socket, "CAN_RAW", 1))
    except OSError as exc:
        name = errno.errorcode.get(exc.errno or 0, str(exc.errno))
        return False, f"the kernel has no AF_CAN sockets ({name}: {exc.strerror})"
    s.close()
    return True, ""


#: ``errno`` of an open that no retry can fix: no AF_CAN in the kernel, no
#: such interface or device, no permission, an argument the driver refuses.
_PERMANENT_ERRNOS = frozenset({errno.EAFNOSUPPORT, errno.EPROTONOSUPPORT, errno.ENODEV,
                               errno.ENXIO, errno.ENOENT, errno.EACCES, errno.EPERM,
                               errno.EINVAL, errno.EADDRNOTAVAIL})
#: What to try without hardware, for the messages.
TRY_WITHOUT_HARDWARE = "--bus udp_multicast:239.74.163.2 --bus-option loopback=true"


def open_bus(spec: str, options: dict[str, Any] | None = None) -> can.BusABC:
    """Open ``INTERFACE:CHANNEL`` with python-can keywords ``options``.

    On ``socketcan`` the bus is a :class:`SocketcanRxBus` (option
    ``rcvbuf_bytes``). A bus that cannot be opened for a reason no retry
    fixes is a :class:`ConfigError` with one line that says what to do: a
    missing driver or package (``can.CanInterfaceNotImplementedError``, an
    ``OSError`` without an errno such as "pcanbasic library not found"), a
    kernel without SocketCAN (``EAFNOSUPPORT``), no such interface or device
    (``ENODEV``, ``ENOENT``), no permission, options the interface refuses
    (``TypeError`` and the like from the driver). A bus that cannot be opened
    right now (an interface that is down: ``ENETDOWN``; a busy device; any
    other ``can.CanError``) raises ``OSError`` or ``can.CanError``: callers
    retry. What python-can logs while opening is kept off the terminal (it
    is part of the message when it explains the failure).
    """
    interface, channel = parse_bus_spec(spec)
    opts = dict(options or {})
    loopback = bool(opts.pop("loopback", False))
    if loopback and interface != "udp_multicast":
        raise ConfigError("loopback=true applies to udp_multicast only")
    if "rcvbuf_bytes" in opts and interface != "socketcan":
        raise ConfigError("rcvbuf_bytes applies to socketcan only")
    with capture_can_logs() as logged:
        try:
            if loopback:
                return loopback_multicast_bus(channel, **opts)
            if interface == "socketcan":
                return socketcan_bus(channel or "", **opts)
            return can.Bus(interface=interface, channel=channel, **opts)
        except ConfigError:
            raise
        except can.CanInterfaceNotImplementedError as exc:
            raise ConfigError(f"--bus {spec}: the interface is not available here "
                              f"({excerpt(str(exc), 160)}); install its driver or package "
                              "(udp_multicast needs msgpack)") from None
        except OSError as exc:
            if exc.errno is not None and exc.errno not in _PERMANENT_ERRNOS:
                raise  # transient: the caller retries
            raise ConfigError(_permanent_os_error(spec, interface, channel, exc, logged)
                              ) from None
        except can.CanError:
            raise  # python-can's own "cannot open now": the caller retries
        except Exception as exc:  # a driver that breaks, options it refuses
            said = f"; python-can logged {logged[0]}" if logged else ""
            raise ConfigError(
                f"--bus {spec}: python-can cannot open it ({type(exc).__name__}: "
                f"{excerpt(str(exc), 160)}{said}); check the interface's driver and its "
                "--bus-option keywords (python-can's documentation of the interface)"
            ) from None


def _permanent_os_error(spec: str, interface: str, channel: str | None, exc: OSError,
                        logged: list[str]) -> str:
    why = exc.strerror or str(exc)
    if interface == "socketcan" and exc.errno in (errno.EAFNOSUPPORT, errno.EPROTONOSUPPORT):
        return (f"--bus {spec}: this kernel has no SocketCAN ({why}); on Linux load it "
                "(sudo modprobe can_raw), or try without hardware: "
                f"{TRY_WITHOUT_HARDWARE}")
    if interface == "socketcan" and exc.errno in (errno.ENODEV, errno.ENXIO):
        name = channel or "can0"
        return (f"--bus {spec}: no CAN interface {name!r} ({why}); list them with "
                f"'ip -details link show type can', or make a virtual one: sudo ip link add "
                f"dev {name} type vcan && sudo ip link set up {name}")
    if exc.errno in (errno.EACCES, errno.EPERM):
        return (f"--bus {spec}: permission denied ({why}); run as a user allowed to use "
                "the device (e.g. in its group) or fix the device's permissions")
    if exc.errno is None:  # a driver's own message: "pcanbasic library not found."
        detail = excerpt(why, 160)
        return (f"--bus {spec}: the driver for {interface} is missing or does not work here "
                f"({detail}); install it (see python-can's page on {interface}) or try "
                f"without hardware: {TRY_WITHOUT_HARDWARE}")
    extra = f"; python-can: {excerpt(logged[0], 120)}" if logged else ""
    return (f"--bus {spec}: cannot open ({why}){extra}; check the interface name and "
            "--bus-option keywords")
