"""Live decoding and classification at a fully loaded 1 Mbit/s bus (8,000 frames/s).

Goal (issue 4): keep up with 8,000 frames/s on python-can's virtual bus with
no drops, using under 50 % of one core for decoding and classification.

A sender thread plays the demo bus of a simulated ride (about 440 frames/s)
plus filler traffic of other ECUs (ids the DBC does not know) up to 8,000
frames/s, in real time, for DURATION_S. The receiving side is the live
chain of `onboard run`: the BusReader thread, then RideSession (decode,
resample, classify) and the MCAP recorder in the main thread. CPU time is
measured per thread (the sender's own cost is excluded).

Run: .venv/bin/python bench/live_bus.py
"""

from __future__ import annotations

import os
import tempfile
import threading
import time

import can
import numpy as np

from onboard.can.bus_reader import BusReader
from onboard.can.dbc import DEMO_DBC, DEMO_SIGNAL_MAP, load_dbc, load_signal_map
from onboard.can.frames import FrameBatch, concat_batches, messages_from_frames
from onboard.can.mcap_format import McapRecorder
from onboard.can.runner import RecorderListener
from onboard.can.session import RideSession
from onboard.can.synth import ride_frames
from onboard.simulation.ride import Leg, scenario_ride
from onboard.vehicle import default_vehicle

RATE_HZ = 8000.0
DURATION_S = 30.0


def thread_cpu_s(native_id: int) -> float:
    """utime + stime of one thread of this process, s (Linux /proc)."""
    with open(f"/proc/self/task/{native_id}/stat") as fh:
        fields = fh.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def loaded_bus(ride_batch: FrameBatch, duration_s: float) -> FrameBatch:
    t0 = float(ride_batch.t_s[0])
    ride = ride_batch.select(ride_batch.t_s < t0 + duration_s)
    n_fill = int(RATE_HZ * duration_s) - len(ride)
    rng = np.random.default_rng(0)
    filler = FrameBatch(np.sort(rng.uniform(t0, t0 + duration_s, n_fill)),
                        (0x400 + rng.integers(0, 128, n_fill)).astype(np.uint32),
                        np.zeros(n_fill, bool), np.full(n_fill, 8, np.uint8),
                        rng.integers(0, 256, (n_fill, 8), dtype=np.uint8),
                        np.zeros(n_fill, np.uint8))
    both = concat_batches([ride, filler])
    return both.select(np.argsort(both.t_s, kind="stable"))


def main() -> None:
    vehicle = default_vehicle()
    db = load_dbc(DEMO_DBC)
    smap = load_signal_map(DEMO_SIGNAL_MAP, db)
    ride = scenario_ride(vehicle, [Leg(2000, "C", 20.0, curve_radius_m=150)], seed=2)
    frames = loaded_bus(ride_frames(ride, db, start_s=time.time()), DURATION_S)
    msgs = messages_from_frames(frames)
    print(f"{len(msgs)} frames over {DURATION_S:.0f} s = {len(msgs) / DURATION_S:.0f} frames/s")

    reader = BusReader(lambda: can.Bus(interface="virtual", channel="bench")).start()
    reader.wait_connected(5.0)

    def send() -> None:
        with can.Bus(interface="virtual", channel="bench", preserve_timestamps=True) as tx:
            t_first = msgs[0].timestamp
            wall0 = time.perf_counter()
            for m in msgs:
                due = wall0 + (m.timestamp - t_first)
                delay = due - time.perf_counter()
                if delay > 0.001:
                    time.sleep(delay)
                tx.send(m)

    with tempfile.TemporaryDirectory() as tmp:
        rec = McapRecorder(tmp)
        session = RideSession(db, smap, vehicle, listeners=[RecorderListener(rec)])
        sender = threading.Thread(target=send, daemon=True)
        cpu0 = time.thread_time()
        reader_cpu0 = thread_cpu_s(reader._thread.native_id or 0)
        wall0 = time.perf_counter()
        sender.start()
        processed = 0
        while sender.is_alive() or processed < reader.received:
            batch = reader.get_batch(timeout_s=0.1, linger_s=0.05)  # as onboard run
            if len(batch):
                session.push(batch)
                processed += len(batch)
            elif not sender.is_alive():
                break
        wall = time.perf_counter() - wall0
        cpu = time.thread_time() - cpu0
        reader_cpu = thread_cpu_s(reader._thread.native_id or 0) - reader_cpu0
        log = session.finish()
        rec.stop()
        reader.stop()
    print(f"received {reader.received}, processed {processed}, dropped {reader.dropped}"
          f"  goal: no drops")
    print(f"decode + resample + classify + MCAP: {cpu:.2f} s CPU in {wall:.1f} s "
          f"= {100 * cpu / wall:.1f} % of one core  goal < 50 %")
    print(f"reader thread (python-can recv + queue): {100 * reader_cpu / wall:.1f} % of one core")
    print(f"classified {sum(r.road_class is not None for r in log.seconds)} s, "
          f"rejected {dict(log.rejected_frames)}")


if __name__ == "__main__":
    main()
