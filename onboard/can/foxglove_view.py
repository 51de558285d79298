"""A live view for Foxglove: the running session served over the Foxglove WebSocket protocol.

``onboard run --foxglove [PORT]`` starts a Foxglove WebSocket server (the
``foxglove-sdk`` package, the ``motoprofile[foxglove]`` extra) so that an
engineer beside the bike opens Foxglove, connects to
``ws://<unit>:PORT`` and sees the ride as it happens. The topics and
schemas are those of the MCAP recording (:mod:`onboard.can.mcap_format`),
so a Foxglove layout made for a recording works live too:

``/signals``
    One message per sample time: speed, front and rear travel, lean and the
    optional quantities in SI (``motoprofile.signal-sample/1``); the Plot
    panel plots ``/signals.speed_mps``, ``/signals.lean_rad``, ...
``/classes``
    One message per classified second (its record: ``class``, ``reason``,
    ``speed_mps``, ``curvature_1pm``, ...), so ``/classes.class`` shows the
    road class in a State Transitions panel.
``/curves``
    One message per detected curve.
``/gps``
    ``foxglove.LocationFix`` for the Map panel.

The server sends only what a client subscribed to, and the session never
waits for it: messages for a slow client are dropped by the SDK, not queued
in the ride. :class:`FoxgloveView` is a
:class:`onboard.can.session.SessionListener`; it is kept apart from the
recorder (a view without a recording works, and the other way round).

Imports the standard library, :mod:`onboard.can.mcap_format`,
:mod:`onboard.classified_log`, :mod:`onboard.errors`, and ``foxglove``
when started.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from onboard.can.mcap_format import (
    JSON_SCHEMAS,
    TOPIC_CLASSES,
    TOPIC_CURVES,
    TOPIC_GPS,
    TOPIC_SIGNALS,
    signal_samples,
)
from onboard.can.session import SessionListener
from onboard.classified_log import curve_to_json, second_to_json
from onboard.errors import ConfigError

if TYPE_CHECKING:
    from onboard.classified_log import SecondRecord
    from onboard.curves import Curve
    from onboard.signals import UniformSignals

__all__ = ["DEFAULT_PORT", "FoxgloveView"]

#: Foxglove's default WebSocket port.
DEFAULT_PORT = 8765


class FoxgloveView(SessionListener):
    """A Foxglove WebSocket server fed by a ride session.

    ``host``/``port``: where it listens (port 0: any free one, see
    :attr:`port`). ``host`` defaults to all interfaces, as a unit on the
    bike is reached over its network; use 127.0.0.1 to keep it local.
    """

    def __init__(self, port: int = DEFAULT_PORT, host: str = "0.0.0.0",
                 name: str = "motoprofile onboard") -> None:
        try:
            import foxglove
        except ImportError:
            raise ConfigError("--foxglove needs the foxglove-sdk package; install it with "
                              "pip install 'motoprofile[foxglove]'") from None
        if not 0 <= port <= 65535:
            raise ConfigError(f"--foxglove {port}: give a TCP port 1..65535 (default "
                              f"{DEFAULT_PORT})")
        self._context = foxglove.Context()
        try:
            self._server = foxglove.start_server(name=name, host=host, port=port,
                                                 context=self._context)
        except Exception as exc:  # the SDK raises its own error for a port in use
            raise ConfigError(f"--foxglove {port}: cannot listen on {host}:{port} ({exc}); "
                              "give another port") from None
        import json

        self._channels = {
            topic: foxglove.Channel(
                topic, message_encoding="json", context=self._context,
                schema=foxglove.Schema(name=schema_name, encoding="jsonschema",
                                       data=json.dumps(schema).encode()))
            for topic, (schema_name, schema) in JSON_SCHEMAS.items()}

    @property
    def port(self) -> int:
        """The port the server listens on."""
        return int(self._server.port)

    def on_signals(self, chunk: UniformSignals) -> None:
        from onboard.signals import CANONICAL

        channel = self._channels[TOPIC_SIGNALS]
        if not channel.has_sinks():
            return  # no client subscribed: nothing to build
        columns = {q: chunk.channel(q) for q in (*CANONICAL, *chunk.extra)}
        for t_ns, doc in signal_samples(chunk.t0_s, chunk.fs_hz, columns):
            channel.log(doc, log_time=t_ns)

    def on_second(self, ride_start_s: float, record: SecondRecord) -> None:
        t_ns = round((ride_start_s + record.t_s) * 1e9)
        self._log(TOPIC_CLASSES, second_to_json(record), t_ns)

    def on_curve(self, ride_start_s: float, curve: Curve) -> None:
        t_ns = round((ride_start_s + curve.start_t_s) * 1e9)
        self._log(TOPIC_CURVES, {**curve_to_json(curve), "start_s": curve.start_t_s}, t_ns)

    def on_gps(self, t_s: float, lat_deg: float, lon_deg: float) -> None:
        t_ns = round(t_s * 1e9)
        sec, nsec = divmod(t_ns, 1_000_000_000)
        self._log(TOPIC_GPS, {"timestamp": {"sec": sec, "nsec": nsec}, "frame_id": "gnss",
                              "latitude": lat_deg, "longitude": lon_deg, "altitude": 0.0,
                              "position_covariance": [0.0] * 9,
                              "position_covariance_type": 0}, t_ns)

    def _log(self, topic: str, doc: dict[str, Any], t_ns: int) -> None:
        import math

        clean = {k: (None if isinstance(v, float) and not math.isfinite(v) else v)
                 for k, v in doc.items()}
        self._channels[topic].log(clean, log_time=t_ns)

    def stop(self) -> None:
        """Stop the server (clients are disconnected)."""
        self._server.stop()
