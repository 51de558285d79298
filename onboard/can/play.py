"""Playing frames on a bus, paced by their time stamps: the sending side of a simulated bike.

:func:`play_on_bus` sends a :class:`~onboard.can.frames.FrameBatch` (for
example :func:`onboard.can.synth.ride_frames` of a simulated ride) on a
python-can bus, in real time or ``speed_factor`` times faster. ``onboard
simulate --bus`` and the demo's bikes (:mod:`motoprofile.playback`) both play
through it; it lives here, below the command layer, because library code
needs it too.

Imports the standard library; python-can and :mod:`onboard` modules above it
in :mod:`onboard.can` (bus, frames) inside the functions.
"""

from __future__ import annotations

import time
from typing import TYPE_CHECKING, Any

from onboard.errors import ConfigError

if TYPE_CHECKING:
    from onboard.can.frames import FrameBatch

__all__ = ["play_on_bus"]


def play_on_bus(spec: str, options: dict[str, Any], batch: FrameBatch,
                speed_factor: float) -> int:
    """Send frames paced by their time stamps / ``speed_factor``; returns frames sent.

    ``spec`` is ``INTERFACE[:CHANNEL]`` (:func:`onboard.can.bus.parse_bus_spec`),
    ``options`` python-can keywords of the bus. On ``virtual`` the frames keep
    their time stamps (``preserve_timestamps``), and a bus nobody in this
    process listens on is refused (python-can's virtual bus does not leave the
    process). A full transmit queue drops the frame, as a real ECU would.
    Raises :class:`~onboard.errors.ConfigError` for a bad factor or a bus
    that cannot be opened.
    """
    import can

    from onboard.can.bus import TRY_WITHOUT_HARDWARE, open_bus, parse_bus_spec
    from onboard.can.frames import messages_from_frames

    if not speed_factor > 0:
        raise ConfigError("--speed-factor must be positive")
    interface, channel = parse_bus_spec(spec)
    if interface == "virtual":
        options = {"preserve_timestamps": True, **options}
    try:
        bus = open_bus(spec, options)
    except (OSError, can.CanError) as exc:
        raise ConfigError(f"--bus {spec}: cannot open ({exc})") from None
    sent = 0
    try:
        if interface == "virtual" and not _virtual_listener(channel):
            raise ConfigError(
                f"--bus {spec}: nobody in this process listens on it, and python-can's "
                "virtual bus does not leave the process (onboard run in another shell "
                f"hears nothing); to play to another process use {TRY_WITHOUT_HARDWARE} "
                "here and in onboard run")
        msgs = messages_from_frames(batch)
        t_first = float(batch.t_s[0])
        wall0 = time.perf_counter()
        for m in msgs:
            due = wall0 + (m.timestamp - t_first) / speed_factor
            delay = due - time.perf_counter()
            if delay > 0.002:
                time.sleep(delay)
            try:
                bus.send(m)
            except can.CanOperationError:
                continue  # a full transmit queue drops the frame, as a real ECU would
            sent += 1
    finally:
        bus.shutdown()
    return sent


def _virtual_listener(channel: str | None, wait_s: float = 2.0) -> bool:
    """Whether another bus of this process is on virtual ``channel`` (waits a little
    for a receiver thread that is still opening)."""
    from can.interfaces import virtual

    key: Any = channel  # python-can keys channels by whatever was given, None too
    end = time.monotonic() + wait_s
    while True:
        if len(virtual.channels.get(key, [])) > 1:  # ours and at least one more
            return True
        if time.monotonic() >= end:
            return False
        time.sleep(0.02)
