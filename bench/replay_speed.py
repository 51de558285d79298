"""Benchmarks of replay's speed profile and of ``replay track`` (issue 6).

Prints figures; asserts nothing about time (benchmarks are not tests).

1. Speed profile: 100 km at 1 m for each rider of Table 4.5 (goal: <= 0.5 s).
2. ``motoprofile replay track`` on a synthetic 1,000 km customer profile
   with 9 seeds x 3 riders (goal: <= 60 s), with its peak memory.
   ``--quick`` leaves this one out.

Run: ``.venv/bin/python bench/replay_speed.py [--quick]``.
"""

from __future__ import annotations

import argparse
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import _testsupport  # noqa: F401  (puts tests/support, the test-only oracles, on sys.path)
from testsupport.synthetic_profiles import synthetic_profile

from onboard.customer_profile import write_customer_profile
from replay.riders import BUILTIN_RIDERS
from replay.speed import speed_profile
from replay.track import track_from_profile


def bench_speed() -> None:
    print("1. speed profile: 100 km at 1 m (synthetic profile)")
    track = track_from_profile(synthetic_profile(100.0, seed=3))
    for rider in BUILTIN_RIDERS.values():
        speed_profile(track.layout, track.trajectory, rider)  # warm-up
        t = time.perf_counter()
        p = speed_profile(track.layout, track.trajectory, rider)
        dt = time.perf_counter() - t
        print(f"   {rider.name:9s}: {p.speed_mps.size:,} points in {dt:.3f} s, "
              f"{len(track.trajectory.curves)} curves, duration {p.duration_s:.0f} s")


def bench_track() -> None:
    print("2. replay track: 1,000 km customer profile, 9 seeds x 3 riders")
    with tempfile.TemporaryDirectory() as tmp:
        prof = Path(tmp) / "customer.json"
        write_customer_profile(prof, synthetic_profile(1000.0, seed=1))
        out = Path(tmp) / "out"
        t = time.perf_counter()
        subprocess.run([sys.executable, "-m", "replay", "track", "--profile", str(prof),
                        "--seeds", "9", "-o", str(out)], check=True, stdout=subprocess.DEVNULL)
        dt = time.perf_counter() - t
        peak_mb = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
        size = sum(p.stat().st_size for p in out.rglob("*") if p.is_file()) / 2**30
        print(f"   {dt:.1f} s wall, largest process {peak_mb:.0f} MB, {size:.2f} GiB written "
              "(hard links counted once per name)")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="leave out the 1,000 km run")
    args = ap.parse_args()
    bench_speed()
    if not args.quick:
        bench_track()
    return 0


if __name__ == "__main__":
    sys.exit(main())
