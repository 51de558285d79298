"""CAN log decoding: the numpy path against cantools, and the whole pipeline from a BLF.

Goals (issue 4): the numpy decoder at least 5 M frames/s and at least 10x
cantools' per-frame decoding in the same run, with identical values; the
whole pipeline (BLF -> frames -> decode -> resample -> classify) at most
1.5x the time of python-can's bare BLFReader iteration over the same file;
MCAP writing at least 100,000 frames/s.

The frames are the demo bus of a simulated ride (onboard/data/demo.dbc,
about 440 frames/s); every signal of the DBC is decoded. Best of 3 runs.

Run: .venv/bin/python bench/can_decode.py
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import can
import numpy as np
from _timing import best_of

from onboard.can.dbc import DEMO_DBC, DEMO_SIGNAL_MAP, load_dbc, load_signal_map
from onboard.can.decode import CantoolsDecoder, NumpyDecoder
from onboard.can.formats import open_reader
from onboard.can.frames import concat_batches, messages_from_frames
from onboard.can.mcap_format import McapRecorder
from onboard.can.session import RideSession
from onboard.can.synth import ride_frames
from onboard.simulation.ride import Leg, scenario_ride
from onboard.vehicle import default_vehicle


def main() -> None:
    vehicle = default_vehicle()
    db = load_dbc(DEMO_DBC)
    smap = load_signal_map(DEMO_SIGNAL_MAP, db)
    ride = scenario_ride(vehicle, [Leg(4000, "B", 25.0, curve_radius_m=200),
                                   Leg(3000, "D", 12.0), Leg(4000, "C", 18.0, 120)], seed=5)
    one = ride_frames(ride, db, start_s=1.78e9)
    print(f"ride: {ride.speed_mps.size / ride.fs_hz:.0f} s, {len(one)} frames")

    # 1. Decoding: every signal of the demo DBC, numpy vs cantools.
    big = concat_batches([one] * 4)
    fast = NumpyDecoder(db)
    t_np = best_of(lambda: fast.decode(big))
    sub = one.select(np.arange(min(len(one), 60_000)))
    ref = CantoolsDecoder(db)
    t_ct = best_of(lambda: ref.decode(sub), repeats=1)
    a, b = fast.decode(sub), ref.decode(sub)
    same = a.counts == b.counts and all(
        np.array_equal(a.signals[k].t_s, v.t_s) and np.array_equal(a.signals[k].value, v.value)
        for k, v in b.signals.items())
    np_fps, ct_fps = len(big) / t_np, len(sub) / t_ct
    print(f"numpy decode:    {np_fps / 1e6:6.2f} M frames/s ({len(big)} frames, all "
          f"{sum(len(m.signals) for m in db.messages)} signals)  goal >= 5 M")
    print(f"cantools decode: {ct_fps / 1e6:6.3f} M frames/s  -> numpy is {np_fps / ct_fps:.0f}x"
          f"  goal >= 10x;  identical values: {same}")

    # 2. Whole pipeline from a BLF file vs bare BLFReader iteration.
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "ride.blf"
        with can.BLFWriter(str(path)) as w:
            for m in messages_from_frames(one, channel=0):
                w.on_message_received(m)

        def bare() -> None:
            for _ in can.BLFReader(str(path)):
                pass

        def pipeline() -> None:
            session = RideSession(db, smap, vehicle, source_digest="bench")
            reader = open_reader(path)
            for batch in reader.batches():
                session.push(batch)
            session.finish(source_counts=reader.counts)

        t_bare = best_of(bare)
        t_pipe = best_of(pipeline)
        print(f"BLF bare iteration: {t_bare:.3f} s ({len(one) / t_bare / 1e3:.0f} k frames/s)")
        print(f"BLF whole pipeline: {t_pipe:.3f} s -> {t_pipe / t_bare:.2f}x  goal <= 1.5x")

        # 3. MCAP recording of raw frames (zstd chunks, one fsync at the end).
        def record() -> None:
            rec = McapRecorder(Path(tmp) / "mcap", flush_s=1e9)
            rec.on_frames(one)
            rec.stop()

        t_rec = best_of(record)
        print(f"MCAP writing: {len(one) / t_rec / 1e3:.0f} k frames/s  goal >= 100 k")


if __name__ == "__main__":
    main()
