"""How the demo's bikes play their rides on a bus, and the onboard unit that hears them.

:func:`playback_for` picks the playback for ``--bus``: on python-can's
``virtual`` bus frames keep the ride's time stamps, so the demo plays
:data:`FAST_SPEED_FACTOR` times faster than real time; every other bus
(SocketCAN above all) stamps frames on arrival, so rides play in real time
with the bike in a child process. :func:`ride_customer` plays one ride to a
live onboard unit (LiveRunner) that records MCAP and spools the log.

Imports the standard library here; numpy and :mod:`onboard` inside the
functions.
"""

from __future__ import annotations

import json
import subprocess
import sys
import threading
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

__all__ = ["FAST_SPEED_FACTOR", "Playback", "playback_for", "ride_customer"]

FAST_SPEED_FACTOR = 400.0
"""Speed factor of the demo on ``virtual`` (time stamps kept, so nothing is squeezed)."""


@dataclass(frozen=True)
class Playback:
    """How the demo plays rides: bus (no channel: one virtual channel per customer),
    python-can keywords of both ends (virtual ``preserve_timestamps``: frames keep the ride's
    time stamps; without it the bus stamps them on sending, as a kernel does), speed factor
    (1 = real time) and why real time ("" when the factor was free)."""

    interface: str
    channel: str | None
    options: dict[str, Any] = field(default_factory=dict)
    speed_factor: float = 1.0
    note: str = ""

    def bus(self, k: int) -> str:  # customer k's bus
        return f"{self.interface}:{self.channel or f'motoprofile-demo-{k}'}"


def playback_for(bus: str, speed_factor: float | None) -> Playback:
    """The playback for ``--bus`` and ``--speed-factor`` (None: the default).

    ``virtual`` keeps the sender's time stamps, so ``speed_factor`` (default
    :data:`FAST_SPEED_FACTOR`) only compresses wall time. Every other
    interface stamps frames on arrival (SocketCAN in the kernel): a faster
    playback would squeeze the ride the onboard unit sees, so only 1 is
    accepted. ``udp_multicast`` stays on the loopback interface.
    """
    from onboard.can.bus import parse_bus_spec
    from onboard.errors import ConfigError

    interface, channel = parse_bus_spec(bus)
    if speed_factor is not None and not speed_factor > 0:
        raise ConfigError("--speed-factor must be positive")
    if interface == "virtual":
        return Playback(interface, channel, {"preserve_timestamps": True},
                        FAST_SPEED_FACTOR if speed_factor is None else speed_factor)
    if channel is None:
        raise ConfigError(f"--bus {bus}: name the channel, e.g. {interface}:vcan0")
    if speed_factor is not None and speed_factor != 1.0:
        raise ConfigError(
            f"--speed-factor {speed_factor:g} on --bus {bus}: {interface} stamps frames on "
            "arrival, so a faster playback would squeeze the ride's time axis; leave "
            "--speed-factor out (real time) or use --bus virtual to play faster")
    return Playback(interface, channel, {"loopback": True} if interface == "udp_multicast" else {},
                    1.0, f"{interface} stamps frames on arrival, so the rides play in real time")


def _play_in_child(bus: str, options: dict[str, Any], legs: list[Any], seed: int) -> int:
    """Play the ride with ``motoprofile onboard simulate`` in a child process; frames sent.

    The bike's ECUs apart from the onboard unit, as on a motorcycle: in one process the
    unit's work starves a sending thread (vcan-vm: gaps up to 0.2 s between frames 5 ms
    apart; from a child process under 0.04 s), and the kernel stamps the frames on arrival.
    """
    from onboard.errors import ConfigError

    def num(x: float) -> str:
        return repr(float(x))  # exact: the child draws the same ride

    argv = [sys.executable, "-m", "motoprofile", "onboard", "simulate", "--bus", bus,
            "--seed", str(seed), "--json"]
    argv += [f"--bus-option={k}={str(v).lower() if isinstance(v, bool) else v}"
             for k, v in options.items()]
    argv += [f"--leg={num(leg.length_m)}:{leg.road_class}:{num(leg.speed_mps)}"
             + (f":{num(leg.curve_radius_m)}" if leg.curve_radius_m else "") for leg in legs]
    res = subprocess.run(argv, capture_output=True, text=True, check=False)
    if res.returncode != 0:  # 2: a user's error, its message says what to do
        raise (ConfigError if res.returncode == 2 else RuntimeError)(
            f"the simulated bike (motoprofile onboard simulate --bus {bus}) failed: "
            f"{res.stderr.strip()}")
    return int(json.loads(res.stdout)["sent"])


def ride_customer(vehicle_id: str, legs: list[Any], seed: int, playback: Playback, bus: str,
                  work: Path, t0_s: float) -> dict[str, Any]:
    """Play the ride over ``legs`` (first frame at ``t0_s``, kept on virtual only) on ``bus``
    to an onboard unit (LiveRunner, one ride) that records MCAP and spools the log under
    ``work/vehicle_id``: from a thread on virtual, else from :func:`_play_in_child`."""
    import numpy as np

    from onboard.can.bus import open_bus
    from onboard.can.bus_reader import BusReader
    from onboard.can.dbc import DEMO_DBC, DEMO_SIGNAL_MAP, load_dbc, load_signal_map
    from onboard.can.mcap_format import McapRecorder
    from onboard.can.play import play_on_bus
    from onboard.can.runner import LiveRunner
    from onboard.can.session import RideSession
    from onboard.can.synth import ride_frames
    from onboard.simulation.ride import scenario_ride
    from onboard.spool import Spool
    from onboard.vehicle import default_vehicle

    vehicle = default_vehicle()
    db = load_dbc(DEMO_DBC)
    smap = load_signal_map(DEMO_SIGNAL_MAP, db)
    ride = scenario_ride(vehicle, legs, seed=seed)
    frames = ride_frames(ride, db, start_s=t0_s)
    folder = work / vehicle_id
    spool = Spool(folder / "spool")
    recorder = McapRecorder(folder / "mcap")

    def make_session(listeners: Any) -> RideSession:
        return RideSession(db, smap, vehicle, fs_hz=200.0, max_gap_s=0.1, vehicle_id=vehicle_id,
                           listeners=listeners)

    reader = BusReader(lambda: open_bus(bus, playback.options)).start()
    reader.wait_connected(30.0)
    stop = threading.Event()
    sent: list[int] = []
    failed: list[BaseException] = []
    play_s = float(frames.t_s[-1] - frames.t_s[0]) / playback.speed_factor
    # Ends the run if the ride's end never arrives (frames lost): a grace after the last frame.
    grace = threading.Timer(120.0, stop.set)

    def send() -> None:
        try:
            sent.append(play_on_bus(bus, playback.options, frames, playback.speed_factor)
                        if playback.interface == "virtual" else
                        _play_in_child(bus, playback.options, legs, seed))
        except BaseException as exc:  # reported below, in the demo's thread
            failed.append(exc)
            stop.set()
        grace.start()

    sender = threading.Thread(target=send, daemon=True)
    try:
        runner = LiveRunner(reader, make_session, spool=spool, recorder=recorder, once=True)
        sender.start()
        result = runner.run(stop)
    finally:
        reader.stop()
        sender.join(play_s + 120.0)
        grace.cancel()
    if failed:
        raise failed[0]
    truth = ride.true_class
    got = {}
    for log in result.logs:
        got = {int(r.t_s): r.road_class for r in log.seconds}
    hits = [got.get(i) == "ABCDEFGH"[c] for i, c in enumerate(truth) if c >= 0 and got.get(i)]
    return {"frames": result.frames, "sent": sent[0] if sent else 0, "dropped": result.dropped,
            "spool": folder / "spool",
            "seconds": sum(len(log.seconds) for log in result.logs),
            "classified_s": sum(r.road_class is not None for log in result.logs
                                for r in log.seconds),
            "accuracy": float(np.mean(hits)) if hits else float("nan"),
            "duration_s": ride.speed_mps.size / ride.fs_hz, "km": float(ride.distance_m[-1]) / 1e3}
