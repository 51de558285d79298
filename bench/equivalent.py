"""Speed of the damage-equivalent track selection (thesis Section 3.2.3).

Goals (loads issue): 1,000 segments x 10 loads solved to proven optimality in
at most 10 s; 10,000 x 20 within a time limit with the gap reported;
agreement with the thesis' enumeration on 50 random small instances. The
baseline in the same run is that enumeration, timed on instances it can do.

Then the short track of a 10 km synthetic track ridden by the expert
(issue 14, item 3): laying out and writing the road, and verifying it by
riding it again, each beside the peer that costs the same kind of work in
the same run, simulating the original ride.

Instances: a severity per segment (lognormal, the roughness and speed of the
segment) raised to a load-specific exponent (3..6) with lognormal scatter
per load, so that loads correlate over segments as they do on real tracks.
An uncorrelated heavy-tailed instance is timed too, as the hard case.

Run: .venv/bin/python bench/equivalent.py
"""

from __future__ import annotations

import time

import _testsupport  # noqa: F401  (puts tests/support, the test-only oracles, on sys.path)
import numpy as np
from testsupport.equivalent_enumeration import enumerate_selection

from replay.equivalent import segment_damage, select_equivalent


def correlated(rng: np.random.Generator, h: int, n: int) -> np.ndarray:
    severity = rng.lognormal(0.0, 1.0, h)
    beta = rng.uniform(3.0, 6.0, n)
    return severity[:, None] ** beta[None, :] * rng.lognormal(0.0, 0.5, (h, n))


def main() -> None:
    rng = np.random.default_rng(2026)
    agree, t_enum, t_milp = 0, 0.0, 0.0
    for _ in range(50):
        h, n = int(rng.integers(4, 15)), int(rng.integers(1, 5))
        d, p = correlated(rng, h, n), float(rng.uniform(0.5, 0.99))
        t = time.perf_counter()
        best, _ = enumerate_selection(d, p)
        t_enum += time.perf_counter() - t
        t = time.perf_counter()
        sel = select_equivalent(d, p)
        t_milp += time.perf_counter() - t
        agree += sel.selected == best
    print(f"50 small instances (4-14 segments): MILP equals enumeration on {agree}/50; "
          f"enumeration {t_enum:.2f} s, MILP {t_milp:.2f} s in total")
    for h, n, limit, kind in ((1000, 10, 60.0, "correlated"), (1000, 10, 60.0, "correlated"),
                              (1000, 10, 60.0, "uncorrelated"), (10000, 20, 60.0, "correlated")):
        d = correlated(rng, h, n) if kind == "correlated" else rng.lognormal(0, 2, (h, n)) ** 2
        sel = select_equivalent(d, 0.9, time_limit_s=limit)
        status = "proven optimal" if sel.optimal else f"not proven, gap {sel.gap:.3g}"
        print(f"{h:>6} x {n:<3} {kind:>12}, p = 0.9: {sel.segments:>5} segments "
              f"({100 * sel.segments / h:.1f} %), {status}, {sel.solve_s:.1f} s "
              f"(limit {limit:.0f} s)")


def short_track() -> None:
    import tempfile
    from pathlib import Path

    from testsupport.synthetic_profiles import synthetic_profile

    from replay.crg import read_crg
    from replay.loads import LoadModel, simulate_loads
    from replay.opencrg import ridden_profile_m
    from replay.riders import builtin_rider
    from replay.run import TrackOptions, write_track
    from replay.short_run import write_short_track
    from replay.track import track_from_profile

    model = LoadModel.default()
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "track"
        track = track_from_profile(synthetic_profile(10.0, seed=3))
        write_track(track, [builtin_rider("expert")], [0], out, TrackOptions(plots=False))
        road = read_crg(out / "seed-0" / "road.crg")
        _, z = ridden_profile_m(road)
        speed = np.loadtxt(out / "seed-0" / "speed-expert.csv", delimiter=",", skiprows=1,
                           usecols=(0, 2))
        t = time.perf_counter()
        ride = simulate_loads(model, road.u_m, z, speed[:, 0], speed[:, 1], out_fs_hz=200.0,
                              until_road_end=True)
        t_orig = time.perf_counter() - t
        cols = ride.columns
        t = time.perf_counter()
        table = segment_damage([("t", cols)], 15.0)
        sel = select_equivalent(table.damage, 0.9, time_limit_s=30.0)
        t_select = time.perf_counter() - t
        keys = [table.keys[i] for i in sel.selected]
        p = dict.fromkeys(table.loads, 0.9)
        roads = {"t": out / "seed-0" / "road.crg"}
        t = time.perf_counter()
        doc = write_short_track(Path(tmp) / "short.crg", keys, {"t": cols}, roads, 15.0, p,
                                model, verify=False)
        t_write = time.perf_counter() - t
        t = time.perf_counter()
        doc = write_short_track(Path(tmp) / "short.crg", keys, {"t": cols}, roads, 15.0, p,
                                model, verify=True)
        t_verify = time.perf_counter() - t - t_write
    w = doc["written"]
    shares = ", ".join(f"{k} {v['share']:.2f}" for k, v in doc["verified"].items())
    print(f"short track of {road.length_m / 1000:.1f} km ({ride.t_s[-1]:.0f} s, expert): "
          f"{w['segments']} segments in {w['pieces']} pieces -> {w['length_m']:.0f} m "
          f"({100 * w['length_share']:.0f} % of the road); verified shares: {shares}")
    print(f"peer, simulating the original ride (200 Hz): {t_orig:.2f} s; segment damage and "
          f"selection: {t_select:.2f} s; layout and write: {t_write:.2f} s; verification "
          f"(riding the short road and its damage): {t_verify:.2f} s "
          f"({t_verify / t_orig:.2f}x the original ride)")


if __name__ == "__main__":
    main()
    short_track()
