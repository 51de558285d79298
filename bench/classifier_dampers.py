"""Cost of damper tables in the onboard classifier: one hour at 200 Hz and at 50 Hz.

With ``[damper.*]`` tables every analysis window gets its own equivalent
damping and its own transfer functions (a Woodbury update: a 2 x 2 inverse per
window and spectral line); without them the transfer functions are computed
once. Prints both in the same run (best of 3), and the peer: the same
windows' transfer functions by a direct 4 x 4 solve per window and line (what
the update replaces), timed on 300 windows and scaled to an hour.

Run: .venv/bin/python bench/classifier_dampers.py
"""

from __future__ import annotations

import numpy as np
from _timing import best_of

from onboard.roughness import classify_roughness
from onboard.simulation.ride import simulate_ride
from onboard.simulation.road import stationary_road
from onboard.vehicle import default_vehicle, mass_damping_stiffness
from replay.loads.sensor_rides import MOTORCYCLE_DAMPERS


def main() -> None:
    base = default_vehicle()
    front, rear = MOTORCYCLE_DAMPERS["asymmetric-digressive"]
    tables = base.replace(damper_front=front, damper_rear=rear)
    for fs in (200.0, 50.0):
        road = stationary_road("C", 60 * 25 + 10, seed=1)
        ride = simulate_ride(base, road, np.full(60_000, 25.0), fs_hz=fs, seed=1)
        n = int(3600 * fs)
        reps = n // ride.speed_mps.size + 1
        cols = [np.tile(a, reps)[:n] for a in (ride.speed_mps, ride.susp_front_m,
                                               ride.susp_rear_m)]
        t_lin = best_of(lambda: classify_roughness(base, fs, *cols), repeats=3)  # noqa: B023
        t_tab = best_of(lambda: classify_roughness(tables, fs, *cols), repeats=3)  # noqa: B023
        print(f"1 h at {fs:.0f} Hz: linear {t_lin:.3f} s, with damper tables {t_tab:.3f} s "
              f"({t_tab / t_lin:.1f}x; {3600 / t_tab:,.0f}x real time)")
    # Peer: the direct solve the Woodbury update replaces, 300 windows x 320 lines.
    m, d, k = mass_damping_stiffness(base)
    f = np.fft.rfftfreq(800, 1 / 200.0)[2:322]
    w = 2 * np.pi * f
    rng = np.random.default_rng(0)

    def direct() -> None:
        for _ in range(300):
            dd = d * rng.uniform(0.5, 2.0)
            z = k[None] - (w**2)[:, None, None] * m[None] + 1j * w[:, None, None] * dd[None]
            np.linalg.solve(z, np.ones((f.size, 4, 2), complex))

    t_direct = best_of(direct, repeats=3) * 3600 / 300
    print(f"peer: a direct 4x4 solve per window and line, scaled to 1 h at 200 Hz: "
          f"{t_direct:.2f} s")
    print("(loaded machine: figures from a shared host)")


if __name__ == "__main__":
    main()
