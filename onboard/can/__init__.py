"""CAN input and recording: from a bus or a log file to classified rides.

The chain follows python-can's split of reading from processing
(``can.Notifier`` -> ``can.Listener``)::

    source                        decode                       classify        listeners
    BusReader (live, thread,  ->  QuantityDecoder          ->  RideSession  -> McapRecorder
      bounded queue, drops)       (DBC + signal map, SI)       (resample,      status line
    open_reader(path) (files)     NumpyDecoder | Cantools      classifier)     spool (runner)

Modules (each imports only those above it in this list, plus :mod:`onboard`
modules outside this package; ``make lint`` checks the order, the layers
contract of ``onboard.can`` in pyproject.toml):

- :mod:`~onboard.can.frames`: :class:`FrameBatch`, frames as numpy columns.
- :mod:`~onboard.can.quiet`: what python-can logs, collected instead of printed.
- :mod:`~onboard.can.layout`: DBC bit layouts and the numpy bit kernels.
- :mod:`~onboard.can.decode`: :class:`NumpyDecoder` (equal to cantools) and
  :class:`CantoolsDecoder`.
- :mod:`~onboard.can.dbc`: :func:`load_dbc`, the signal map
  (:func:`load_signal_map`, checked against the DBC), the demo bus.
- :mod:`~onboard.can.quantities`: DBC signals -> canonical SI quantities.
- :mod:`~onboard.can.logreader`: :class:`~onboard.can.logreader.FrameReader`,
  the base of every log reader (compressed files, one bus of several, damage
  counted), and python-can's readers behind it.
- :mod:`~onboard.can.textlog`: the text formats' base (a bad line skipped,
  a cut last line told from a complete one).
- One module per format: :mod:`~onboard.can.asc`, :mod:`~onboard.can.candump`,
  :mod:`~onboard.can.trc`, :mod:`~onboard.can.can_csv` (python-can's CSV),
  :mod:`~onboard.can.blf` (with its numpy fast path).
- :mod:`~onboard.can.mcap_format`: MCAP schemas, :class:`McapRecorder`,
  the recovering reader :func:`read_recording` and the ``.mcap`` frame reader.
- :mod:`~onboard.can.mf4`: MF4 files: decoded signals (the channel map,
  units) and the bus-logging frame reader.
- :mod:`~onboard.can.formats`: the suffix table (:data:`READERS`),
  :func:`open_reader` and :func:`is_can_log`; above every format module, and
  none imports it.
- :mod:`~onboard.can.session`: :class:`RideSession`, decode -> resample ->
  classify -> listeners.
- :mod:`~onboard.can.files`: a log file's (or a decoded MF4's) rides, cut at
  long gaps, each through its own session.
- :mod:`~onboard.can.pycan_adapter`: the one place that overrides python-can
  internals (SocketCAN drop counts, loopback multicast), with the version
  range it was checked against.
- :mod:`~onboard.can.bus`: :func:`open_bus`, :func:`af_can_available`,
  python-can's own configuration (:func:`~onboard.can.bus.bus_from_config`).
- :mod:`~onboard.can.bus_reader`: :class:`BusReader`, the reading thread.
- :mod:`~onboard.can.runner`: :class:`LiveRunner`, the loop of ``onboard run``.
- :mod:`~onboard.can.foxglove_view`: the live view over the Foxglove
  WebSocket protocol (``onboard run --foxglove``).
- :mod:`~onboard.can.synth`: a simulated motorcycle's bus (``onboard simulate``).
- :mod:`~onboard.can.play`: :func:`play_on_bus`, frames sent paced by their time
  stamps (``onboard simulate --bus``, the demo's bikes).

Nothing here imports :mod:`fleet` or :mod:`replay`; uploading logs from the
spool is the fleet uploader's job.
"""

from __future__ import annotations

from onboard.can.bus import af_can_available, open_bus
from onboard.can.bus_reader import BusReader
from onboard.can.dbc import (
    DEMO_DBC,
    DEMO_SIGNAL_MAP,
    SignalMap,
    check_signal_map,
    load_dbc,
    load_signal_map,
)
from onboard.can.decode import CantoolsDecoder, NumpyDecoder
from onboard.can.formats import READERS, is_can_log, open_reader
from onboard.can.frames import FrameBatch, frames_from_messages, messages_from_frames
from onboard.can.mcap_format import McapRecorder, read_recording
from onboard.can.session import RideSession, SessionListener

__all__ = [
    "DEMO_DBC",
    "DEMO_SIGNAL_MAP",
    "READERS",
    "BusReader",
    "CantoolsDecoder",
    "FrameBatch",
    "McapRecorder",
    "NumpyDecoder",
    "RideSession",
    "SessionListener",
    "SignalMap",
    "af_can_available",
    "check_signal_map",
    "frames_from_messages",
    "is_can_log",
    "load_dbc",
    "load_signal_map",
    "messages_from_frames",
    "open_bus",
    "open_reader",
    "read_recording",
]
