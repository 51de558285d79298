"""Speed of the built-in load model (replay.loads).

Goal (loads issue): simulation at least 1,000x real time on one core. The
baseline in the same run is the pure-Python twin of the kernel (the
specification the compiled step loop is tested against), timed on a
shorter ride and scaled.

Run pinned to one core: taskset -c 0 .venv/bin/python bench/loads.py
"""

from __future__ import annotations

import numpy as np
from _timing import best_of

from onboard.simulation.road import stationary_road
from replay.loads import KERNEL, LoadModel, simulate_loads


def main() -> None:
    model = LoadModel.default()
    road = stationary_road("D", 20.0 * 600 + 50.0, seed=1)
    s = np.arange(road.z_m.size) * road.ds_m
    t, v = np.array([0.0, 600.0]), np.array([20.0, 20.0])
    simulate_loads(model, s[:2000], road.z_m[:2000], np.array([0.0, 1.0]),
                   np.array([5.0, 5.0]))  # warm up
    best = best_of(lambda: simulate_loads(model, s, road.z_m, t, v), repeats=3)
    print(f"kernel: {KERNEL}; step {model.step_s * 1e3:.1f} ms, contact {model.contact_length_m} m")
    print(f"600 s ride (12 km, class D, 20 m/s): {best:.3f} s -> {600 / best:,.0f}x real time "
          f"(goal >= 1,000x)")
    short = 20.0
    t_py = best_of(lambda: simulate_loads(model, s, road.z_m, np.array([0.0, short]), v,
                                          kernel="python"), repeats=1)
    print(f"baseline, pure-Python twin: {short / t_py:,.0f}x real time -> compiled kernel is "
          f"{(600 / best) / (short / t_py):.0f}x faster")



if __name__ == "__main__":
    main()
