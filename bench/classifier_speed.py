"""Speed and memory of the onboard roughness classifier.

Batch: one hour at 200 Hz (720,000 samples per channel), goal at most 0.36 s
on one core (10,000x real time) with peak memory under 200 MB. Streaming: one
second of 200 Hz data at a time, cost as a fraction of one core (goal under
1 %). The baseline in the same run is the straightforward implementation: a loop
over windows with scipy's periodogram, python-control's frequency response
and dense Gaussian band weights per window.

Run pinned to one core: taskset -c 0 .venv/bin/python bench/classifier_speed.py
"""

from __future__ import annotations

import resource
import tracemalloc

import numpy as np
from _timing import best_of

from onboard.iso8608 import band_weights
from onboard.roughness import RoughnessClassifier, classify_roughness
from onboard.simulation.ride import simulate_ride
from onboard.simulation.road import stationary_road
from onboard.vehicle import default_vehicle

FS_HZ = 200.0



def main() -> None:
    vehicle = default_vehicle()
    # A real response for one minute, tiled to an hour: the classifier's cost
    # does not depend on the content, and simulating an hour is the slow part.
    road = stationary_road("C", 60 * 25 + 10, seed=1)
    ride = simulate_ride(vehicle, road, np.full(60_000, 25.0), fs_hz=FS_HZ, seed=1)
    n = int(3600 * FS_HZ)
    reps = n // ride.speed_mps.size + 1
    speed = np.tile(ride.speed_mps, reps)[:n]
    sf = np.tile(ride.susp_front_m, reps)[:n]
    sr = np.tile(ride.susp_rear_m, reps)[:n]
    classify_roughness(vehicle, FS_HZ, speed[:4000], sf[:4000], sr[:4000])  # warm up

    t_batch = best_of(lambda: classify_roughness(vehicle, FS_HZ, speed, sf, sr), repeats=5)
    tracemalloc.start()
    classify_roughness(vehicle, FS_HZ, speed, sf, sr)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    input_mb = 3 * n * 8 / 1e6
    print(f"batch, 1 h at 200 Hz: {t_batch:.3f} s  ({3600 / t_batch:,.0f}x real time; "
          f"goal <= 0.36 s)")
    print(f"  peak memory traced during classification: {peak / 1e6:.0f} MB "
          f"(input arrays {input_mb:.0f} MB; goal < 200 MB); "
          f"process max RSS {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e3:.0f} MB")

    # Baseline: the straightforward per-window implementation (scipy.signal
    # periodogram per window, dense band weights, Eq. 3.15), timed on 600
    # windows and scaled to an hour.
    from scipy.signal import periodogram

    from onboard.iso8608 import classify_bands
    from onboard.transfer import travel_response

    def naive(n_windows: int) -> None:
        per, w = int(FS_HZ), int(4 * FS_HZ)
        for k in range(2, 2 + n_windows):
            sl = slice(k * per - 300, k * per - 300 + w)
            v = float(np.mean(speed[sl]))
            f, pf = periodogram(sf[sl], FS_HZ, window="hann", detrend="linear")
            _, pr = periodogram(sr[sl], FS_HZ, window="hann", detrend="linear")
            h = travel_response(vehicle, f[2:], v)
            g = v * (pf[2:] + pr[2:]) / (np.abs(h.front) ** 2 + np.abs(h.rear) ** 2)
            wts = band_weights(f[2:] / v)
            with np.errstate(invalid="ignore"):
                classify_bands((wts @ g) / wts.sum(axis=1))

    t_naive = best_of(lambda: naive(600), repeats=2) * 3600 / 600
    print(f"  baseline, naive per-window loop (scipy periodogram, dense weights), scaled to 1 h: "
          f"{t_naive:.2f} s -> motoprofile is {t_naive / t_batch:.1f}x faster")

    # Streaming: push one second at a time.
    per = int(FS_HZ)
    seconds = 600

    def stream() -> None:
        c = RoughnessClassifier(vehicle, FS_HZ)
        for k in range(seconds):
            c.push(speed[k * per:(k + 1) * per], sf[k * per:(k + 1) * per],
                   sr[k * per:(k + 1) * per])
        c.finish()

    t_stream = best_of(stream, repeats=3)
    frac = t_stream / seconds
    print(f"streaming, 1 s chunks: {1e3 * frac:.2f} ms per second of data = "
          f"{100 * frac:.2f} % of one core (goal < 1 %)")


if __name__ == "__main__":
    main()
