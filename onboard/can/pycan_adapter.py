"""The one place where onboard reaches into python-can's private internals.

python-can has no public hook for two things the live unit needs, so this
module overrides python-can's internals for them, and nothing else in
onboard does (the rest uses ``can.Bus``, ``can.util.load_config``,
``can.Message`` and the reader and writer classes only):

- :class:`SocketcanRxBus`: SocketCAN with the kernel's count of frames it
  dropped (``SO_RXQ_OVFL``). python-can's ``SocketcanBus._recv_internal``
  reads only the time stamp from the ancillary data, so this class
  overrides ``_recv_internal`` (using ``self.socket``, ``self._is_filtered``
  and ``can.interfaces.socketcan.socketcan.dissect_can_frame``).
- :func:`loopback_multicast_bus`: ``udp_multicast`` joined and sent on
  127.0.0.1 only (tests and demos never put a packet on a network).
  python-can builds its socket inside ``UdpMulticastBus.__init__`` on the
  default interface; this overrides ``GeneralPurposeUdpMulticastBus.
  _create_socket`` and builds the bus without that ``__init__`` (setting
  ``_multicast`` and ``_can_protocol`` itself).

Both were written against and tested with python-can :data:`CHECKED_RANGE`
(``tests/onboard/can/test_pycan_adapter.py`` checks every name used here).
With another python-can, :func:`internals_problem` says which name is
missing or that the version is unchecked; then :func:`socketcan_bus` falls
back to python-can's plain SocketcanBus (no drop count) and the loopback bus
is refused with a one-line message, instead of failing inside python-can.

Imports the standard library and python-can.
"""

from __future__ import annotations

import errno
import select
import socket
import struct
from pathlib import Path
from typing import Any

import can
from can.interfaces.socketcan import SocketcanBus as _SocketcanBus
from can.interfaces.socketcan.socketcan import dissect_can_frame

from onboard.errors import ConfigError

__all__ = [
    "CHECKED_RANGE",
    "DEFAULT_RCVBUF_BYTES",
    "SocketcanRxBus",
    "internals_problem",
    "loopback_multicast_bus",
    "python_can_version",
    "socketcan_bus",
]

#: python-can versions this adapter was checked against: ``low <= v < high``.
CHECKED_RANGE: tuple[tuple[int, int], tuple[int, int]] = ((4, 6), (4, 7))

#: Kernel receive buffer asked for on socketcan, bytes. A CAN frame costs
#: about 770 bytes of buffer (the 212992-byte default holds ~278 frames), so
#: this holds ~10,000 frames: several seconds of a full 500 kbit/s bus.
DEFAULT_RCVBUF_BYTES = 8 * 2**20

# Linux socket option numbers (asm-generic/socket.h) that Python's socket
# module does not export.
_SO_RCVBUFFORCE = getattr(socket, "SO_RCVBUFFORCE", 33)
_SO_RXQ_OVFL = getattr(socket, "SO_RXQ_OVFL", 40)
_SO_TIMESTAMPNS = 35
_IFF_UP = 0x1
_CANFD_MTU = 72
_CAN_EFF_FLAG, _CAN_RTR_FLAG, _CAN_ERR_FLAG = 0x80000000, 0x40000000, 0x20000000
_TIMESPEC = struct.Struct("@ll")
_OVFL = struct.Struct("@I")
_ANCILLARY_BYTES = socket.CMSG_SPACE(_TIMESPEC.size) + socket.CMSG_SPACE(_OVFL.size) if hasattr(
    socket, "CMSG_SPACE") else 0


def python_can_version() -> tuple[int, int]:
    """(major, minor) of the installed python-can."""
    parts = [*can.__version__.split("."), "0"][:2]
    return int(parts[0]), int("".join(ch for ch in parts[1] if ch.isdigit()) or 0)


def internals_problem() -> str | None:
    """None if the internals this module overrides are there in a checked version, else
    what is wrong (an unchecked version, or the first missing name)."""
    low, high = CHECKED_RANGE
    have = python_can_version()
    if not low <= have < high:
        return (f"python-can {can.__version__} is outside the range this adapter was "
                f"checked against ({low[0]}.{low[1]} <= v < {high[0]}.{high[1]})")
    import importlib

    for module, name in _INTERNALS:
        try:
            owner: Any = importlib.import_module(module)
        except ImportError:
            return f"python-can {can.__version__} has no module {module}"
        for part in name.split("."):
            owner = getattr(owner, part, None)
        if owner is None:
            return f"python-can {can.__version__} has no {module}.{name}"
    return None


#: Every python-can name this module relies on beyond the public API (module, name).
_INTERNALS = (
    ("can.interfaces.socketcan", "SocketcanBus._recv_internal"),
    ("can.interfaces.socketcan.socketcan", "dissect_can_frame"),
    ("can.interfaces.udp_multicast", "UdpMulticastBus.DEFAULT_GROUP_IPv4"),
    ("can.interfaces.udp_multicast.bus", "GeneralPurposeUdpMulticastBus._create_socket"),
    ("can.interfaces.udp_multicast.utils", "is_msgpack_installed"),
    ("can", "CanProtocol.CAN_FD"),
)


def socketcan_bus(channel: str, **kwargs: Any) -> can.BusABC:
    """A :class:`SocketcanRxBus` where the internals fit, else python-can's SocketcanBus
    (``rcvbuf_bytes`` then dropped: the plain bus has no such option)."""
    if internals_problem() is None:
        return SocketcanRxBus(channel, **kwargs)
    from can.interfaces.socketcan import SocketcanBus

    kwargs.pop("rcvbuf_bytes", None)
    return SocketcanBus(channel=channel, **kwargs)


def loopback_multicast_bus(channel: str | None, **kwargs: Any) -> can.BusABC:
    """python-can's UdpMulticastBus bound to the loopback interface only (IPv4)."""
    problem = internals_problem()
    if problem is not None:
        raise ConfigError(f"udp_multicast with loopback=true: {problem}; leave loopback out "
                          "(python-can's own udp_multicast) or install python-can "
                          f"{CHECKED_RANGE[0][0]}.{CHECKED_RANGE[0][1]}.x")
    from can.interfaces.udp_multicast import UdpMulticastBus
    from can.interfaces.udp_multicast.bus import GeneralPurposeUdpMulticastBus

    group = channel or UdpMulticastBus.DEFAULT_GROUP_IPv4
    try:
        socket.inet_aton(group)
    except OSError:
        raise ConfigError(f"udp_multicast loopback needs an IPv4 group, got {group!r}") from None

    class _Loopback(GeneralPurposeUdpMulticastBus):
        def _create_socket(self, address_family: socket.AddressFamily) -> socket.socket:
            sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            try:
                lo = socket.inet_aton("127.0.0.1")
                sock.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_IF, lo)
                sock.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_TTL, 0)
                sock.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_LOOP, 1)
                sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
                sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEPORT, 1)
                sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4 * 2**20)
                sock.bind(("", self.port))
                sock.setsockopt(socket.IPPROTO_IP, socket.IP_ADD_MEMBERSHIP,
                                socket.inet_aton(self.group) + lo)
            except OSError as exc:
                sock.close()
                raise can.CanInitializationError(f"loopback multicast: {exc}") from exc
            return sock

    class _Bus(UdpMulticastBus):
        # python-can builds its socket in __init__; this replaces only that
        # part (the attribute names are python-can 4.x's, checked by a test).
        def __init__(self, channel: str, port: int = 43113, fd: bool = True,
                     **kw: Any) -> None:
            from can.interfaces.udp_multicast.utils import is_msgpack_installed

            is_msgpack_installed()
            can.BusABC.__init__(self, channel, **kw)
            self._multicast = _Loopback(channel, port, 0)
            self._can_protocol = can.CanProtocol.CAN_FD if fd else can.CanProtocol.CAN_20

    return _Bus(group, **kwargs)


class SocketcanRxBus(_SocketcanBus):
    """python-can's SocketcanBus with a sized receive buffer and the kernel's drop count.

    ``rcvbuf_bytes``: receive buffer asked for, bytes (``SO_RCVBUFFORCE`` as
    root, else ``SO_RCVBUF``, which ``net.core.rmem_max`` caps); the kernel's
    figure, which counts its overhead, is :attr:`rcvbuf_bytes`.
    :attr:`kernel_dropped`: frames the kernel dropped on this socket because
    the buffer was full (``SO_RXQ_OVFL``; known when the next frame arrives).
    Opening an interface that exists but is down raises ``OSError``
    (``ENETDOWN``): a socket bound to it would receive nothing.
    """

    def __init__(self, channel: str = "", *, rcvbuf_bytes: int = DEFAULT_RCVBUF_BYTES,
                 **kwargs: Any) -> None:
        super().__init__(channel=channel, **kwargs)
        try:
            if channel and not _interface_up(channel):
                raise OSError(errno.ENETDOWN, f"interface {channel} is down "
                              f"(bring it up: ip link set {channel} up)")
            sock = self.socket
            try:
                sock.setsockopt(socket.SOL_SOCKET, _SO_RCVBUFFORCE, int(rcvbuf_bytes))
            except PermissionError:
                # Not root: the unprivileged option, capped by net.core.rmem_max.
                sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, int(rcvbuf_bytes))
            sock.setsockopt(socket.SOL_SOCKET, _SO_RXQ_OVFL, 1)
        except BaseException:
            self.shutdown()
            raise
        self.rcvbuf_bytes = sock.getsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF)
        self.kernel_dropped = 0

    def _recv_internal(self, timeout: float | None) -> tuple[can.Message | None, bool]:
        # python-can's own receive accepts only the time stamp as ancillary
        # data; this one also reads the drop counter that SO_RXQ_OVFL adds.
        try:
            ready, _, _ = select.select([self.socket], [], [], timeout)
            if not ready:
                return None, self._is_filtered
            cf, ancillary, msg_flags, addr = self.socket.recvmsg(_CANFD_MTU, _ANCILLARY_BYTES)
        except OSError as exc:
            raise can.CanOperationError(f"Failed to receive: {exc.strerror}",
                                        exc.errno) from exc
        stamp = 0.0
        for level, kind, data in ancillary:
            if level != socket.SOL_SOCKET:
                continue
            if kind == _SO_TIMESTAMPNS:
                sec, nsec = _TIMESPEC.unpack_from(data)
                stamp = sec + nsec * 1e-9
            elif kind == _SO_RXQ_OVFL:
                self.kernel_dropped = _OVFL.unpack_from(data)[0]
        can_id, dlc, flags, payload = dissect_can_frame(cf)
        ext = bool(can_id & _CAN_EFF_FLAG)
        msg = can.Message(
            timestamp=stamp, channel=self.channel or (addr[0] if addr else None),
            arbitration_id=can_id & (0x1FFFFFFF if ext else 0x7FF), is_extended_id=ext,
            is_remote_frame=bool(can_id & _CAN_RTR_FLAG),
            is_error_frame=bool(can_id & _CAN_ERR_FLAG), is_fd=len(cf) == _CANFD_MTU,
            is_rx=not msg_flags & socket.MSG_DONTROUTE, bitrate_switch=bool(flags & 0x01),
            error_state_indicator=bool(flags & 0x02), dlc=dlc, data=payload)
        return msg, self._is_filtered


def _interface_up(name: str) -> bool:
    """Whether network interface ``name`` is administratively up (True if unknown)."""
    try:
        flags = Path(f"/sys/class/net/{name}/flags").read_text()
    except OSError:
        return True
    return bool(int(flags, 16) & _IFF_UP)
