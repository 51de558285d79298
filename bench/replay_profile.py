"""Benchmark of replay's vertical profile (issue 6): prints figures, asserts nothing.

100 km at 5 cm (2 M points) of class C with the thesis' 1,000 sines, by the
chirp-z evaluator and by the FFT generator, against the plain 1,000-sine sum
in the same run (goal: <= 1 s and >= 50x faster), and the octave-band PSD of
each against G_d (same PSD: within 0.1 decade).

Run: ``.venv/bin/python bench/replay_profile.py``.
"""

from __future__ import annotations

import sys
import time

import numpy as np

from onboard.iso8608 import BAND_CENTRES_CPM, gd_m3, gd_n0_m3, smooth_octave_bands
from onboard.profile import profile_psd
from onboard.simulation.road import ClassLayout, iso_sines, sine_sum_m
from replay.road import RoadGenerator, RoadSettings


def _psd_dev(z: np.ndarray, ds: float, gd0: float) -> float:
    n, psd = profile_psd(z, ds)
    smoothed, _ = smooth_octave_bands(n[1:], psd[1:])
    inside = (BAND_CENTRES_CPM / 2 >= 0.011) & (BAND_CENTRES_CPM * 2 <= 2.83)
    return float(np.max(np.abs(np.log10(smoothed[inside] / gd_m3(BAND_CENTRES_CPM[inside],
                                                                   gd0)))))


def bench_road() -> None:
    ds, length = 0.05, 100_000.0
    gd0 = gd_n0_m3("C")
    layout = ClassLayout.uniform("C", length)
    print("vertical profile: 100 km of class C at 5 cm")
    for method in ("sines", "fft"):
        gen = RoadGenerator(layout, RoadSettings(method=method), seed=1)
        gen.chunk(0, 10)  # warm-up (spectrum, FFT plans)
        gen = RoadGenerator(layout, RoadSettings(method=method), seed=1)
        t = time.perf_counter()
        z = gen.elevation_m()
        dt = time.perf_counter() - t
        print(f"   {method:5s}: {z.size:,} points in {dt:.3f} s; octave PSD within "
              f"{_psd_dev(z, ds, gd0):.3f} decade of G_d")
        if method == "sines":
            fast_s, z_fast = dt, z
    spec = iso_sines(gd0, seed=1)
    s = np.arange(z_fast.size) * ds
    t = time.perf_counter()
    plain = sine_sum_m(spec, s)
    dt = time.perf_counter() - t
    print(f"   plain 1,000-sine sum: {dt:.1f} s -> chirp-z is {dt / fast_s:.0f}x faster; "
          f"max |difference| {np.max(np.abs(plain - z_fast)):.2e} m; octave PSD within "
          f"{_psd_dev(plain, ds, gd0):.3f} decade")



if __name__ == "__main__":
    bench_road()
    sys.exit(0)
