"""Reading a live bus apart from processing it: a thread, a bounded queue, reconnection.

:class:`BusReader` is the reading half of python-can's Notifier/Listener
split: a thread receives frames and puts them into a bounded queue without
ever waiting for the consumer; when the queue is full a frame is dropped and
counted (:attr:`BusReader.dropped`, which also adds the kernel's count of a
socketcan bus, :attr:`onboard.can.pycan_adapter.SocketcanRxBus.kernel_dropped`).
A bus that fails (``OSError``, ``can.CanError``) is closed and reopened with
exponential backoff; the state (:attr:`BusReader.state`) says so for the
status line. The consumer takes whole batches with :meth:`BusReader.get_batch`.
The bus itself comes from the caller's ``open_fn``, usually
:func:`onboard.can.bus.open_bus`.

Imports the standard library, python-can, :mod:`onboard.errors` and
:mod:`onboard.can.frames`.
"""

from __future__ import annotations

import queue
import threading
import time
from collections.abc import Callable

import can

from onboard.can.frames import FrameBatch, empty_batch, frames_from_messages
from onboard.errors import ConfigError, excerpt

__all__ = ["BusReader"]


class BusReader:
    """A thread that reads a bus into a bounded queue and survives bus loss.

    Parameters
    ----------
    open_fn:
        Opens the bus (e.g. ``lambda: open_bus(spec, options)``).
    max_queue:
        Frames the queue holds; beyond that new frames are dropped and counted.
    backoff_s:
        First and longest wait between reconnection attempts, s (doubling).
    recv_timeout_s:
        How long one ``recv`` waits, s (bounds how fast :meth:`stop` returns).

    Counters: :attr:`received` frames (error frames included, which also
    count in :attr:`error_frames`), :attr:`dropped` (queue full plus
    :attr:`kernel_dropped`), :attr:`open_attempts`, :attr:`reconnects`,
    :attr:`bus_errors`.
    """

    def __init__(self, open_fn: Callable[[], can.BusABC], *, max_queue: int = 200_000,
                 backoff_s: tuple[float, float] = (0.2, 5.0),
                 recv_timeout_s: float = 0.05) -> None:
        self._open_fn = open_fn
        self._queue: queue.Queue[can.Message] = queue.Queue(maxsize=max_queue)
        self.backoff_s = backoff_s
        self.recv_timeout_s = recv_timeout_s
        self.received = 0
        self.queue_dropped = 0
        self.error_frames = 0
        self.open_attempts = 0
        self._kernel_closed = 0  # kernel drops on buses already closed
        self._kernel_now = 0  # ... and on the open one
        self.reconnects = 0
        self.bus_errors = 0
        self.state = "starting"
        self.last_error = ""
        self._stop = threading.Event()
        self._connected = threading.Event()
        self._thread = threading.Thread(target=self._loop, name="can-reader", daemon=True)

    @property
    def kernel_dropped(self) -> int:
        """Frames the kernel dropped before this reader got them (socketcan's SO_RXQ_OVFL)."""
        return self._kernel_closed + self._kernel_now

    @property
    def dropped(self) -> int:
        """All frames lost: queue full plus kernel drops."""
        return self.queue_dropped + self.kernel_dropped

    def start(self) -> BusReader:
        """Start reading."""
        self._thread.start()
        return self

    def wait_connected(self, timeout_s: float) -> bool:
        """Wait until the bus is open (True) or the timeout passes (False)."""
        return self._connected.wait(timeout_s)

    def stop(self) -> None:
        """Stop the thread and close the bus."""
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout=5.0)

    def _loop(self) -> None:
        bus: can.BusABC | None = None
        wait = self.backoff_s[0]
        put = self._queue.put_nowait
        while not self._stop.is_set():
            if bus is None:
                self.open_attempts += 1
                try:
                    bus = self._open_fn()
                except (OSError, can.CanError, ConfigError) as exc:
                    # Even a "permanent" failure is retried here: the bus was
                    # there before (a USB adapter unplugged may come back).
                    self._lost(f"cannot open the bus: {excerpt(str(exc), 160)}")
                    self._stop.wait(wait)
                    wait = min(2 * wait, self.backoff_s[1])
                    continue
                if self.state != "starting":
                    self.reconnects += 1
                self.state = "connected"
                self._connected.set()
                wait = self.backoff_s[0]
            try:
                msg = bus.recv(self.recv_timeout_s)
            except (OSError, can.CanError, ValueError) as exc:
                self.bus_errors += 1
                self._lost(f"bus lost: {exc}")
                try:
                    bus.shutdown()
                except Exception:
                    pass
                bus = None
                self._kernel_closed += self._kernel_now
                self._kernel_now = 0
                continue
            if msg is None:
                continue
            self._kernel_now = getattr(bus, "kernel_dropped", 0)
            self.received += 1
            if msg.is_error_frame:
                self.error_frames += 1
            try:
                put(msg)
            except queue.Full:
                self.queue_dropped += 1
        if bus is not None:
            bus.shutdown()

    def _lost(self, why: str) -> None:
        self.state = "reconnecting"
        self.last_error = why
        self._connected.clear()

    def get_batch(self, timeout_s: float = 0.1, max_frames: int = 65536,
                  linger_s: float = 0.0) -> FrameBatch:
        """Queued frames (up to ``max_frames``), waiting up to ``timeout_s`` for the first.

        ``linger_s``: after the first frame, keep collecting for this long, so
        the consumer processes a few large batches instead of many tiny ones
        (each push has a fixed cost); it bounds the added latency.
        """
        try:
            first = self._queue.get(timeout=timeout_s)
        except queue.Empty:
            return empty_batch()
        msgs = [first]
        get_nowait = self._queue.get_nowait
        deadline = time.monotonic() + linger_s
        while len(msgs) < max_frames:
            try:
                msgs.append(get_nowait())
                continue
            except queue.Empty:
                pass
            left = deadline - time.monotonic()
            if left <= 0:
                break
            try:
                msgs.append(self._queue.get(timeout=left))
            except queue.Empty:
                break
        return frames_from_messages(msgs)
