"""Accuracy of the onboard roughness classifier on synthetic rides with known truth.

Prints a confusion matrix (true class x classified class, null counted as its
own column), accuracy per speed bin, the G_d(n0) estimate's bias, and accuracy
per model mismatch (simulation vehicle != classifier vehicle). Larger than the
test suite's sweep: classes A-H, speeds 5-60 m/s, several road seeds, 100 and
200 Hz. Then the rides of nonlinear dampers (issue 16): replay's nonlinear load
model with motorcycle damper tables, 50 Hz, 1 mm travel, a 10 Hz speed
message; per ride the classifier with the tables, and without them with a
linear coefficient taken two ways a vehicle file might hold it (the tables'
slope at 0 m/s, and the least-squares line through the tables over +-1 m/s).

Run: .venv/bin/python bench/classification_accuracy.py [--duration-s 40] [--seeds 2]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from onboard.iso8608 import CLASSES, gd_n0_m3
from onboard.roughness import classify_roughness
from onboard.simulation.mismatch import mismatched_vehicles
from onboard.simulation.ride import random_speed_profile, simulate_ride
from onboard.simulation.road import piecewise_road, stationary_road
from onboard.vehicle import default_vehicle

SPEEDS = (5.0, 10.0, 15.0, 20.0, 25.0, 30.0, 35.0, 40.0, 45.0, 50.0, 55.0, 60.0)


def interior(n: int, half: int = 2) -> np.ndarray:
    k = np.arange(n)
    return (k >= half) & (k < n - half)


def stationary_sweep(vehicle, sim, classes, duration_s, seeds, fs_hz):
    """(true, predicted, speed, log10 G_d(n0) error) of every interior second of stationary
    rides; the error is log10 of the estimate over the class centre the road was made with."""
    rows = []
    for ci, cls in enumerate(classes):
        for vi, v in enumerate(SPEEDS):
            for seed in range(seeds):
                road = stationary_road(cls, v * duration_s + 10, seed=1000 * ci + 10 * vi + seed)
                ride = simulate_ride(sim, road, np.full(int(duration_s * 1000), v),
                                     fs_hz=fs_hz, seed=seed)
                r = classify_roughness(vehicle, fs_hz, ride.speed_mps, ride.susp_front_m,
                                       ride.susp_rear_m)
                sel = interior(len(r))
                err = np.log10(r.gd_n0_m3 / gd_n0_m3(ci))
                for t, p, e in zip(ride.true_class[: len(r)][sel], r.class_index[sel], err[sel],
                                   strict=True):
                    rows.append((int(t), int(p), v, float(e)))
    return np.array(rows)


def confusion(rows: np.ndarray) -> str:
    labels = [*CLASSES, "null"]
    m = np.zeros((8, 9), dtype=int)
    for t, p, *_ in rows:
        m[int(t), int(p) if p >= 0 else 8] += 1
    lines = ["true\\got " + " ".join(f"{x:>5}" for x in labels)]
    for i, cls in enumerate(CLASSES):
        if m[i].sum():
            lines.append(f"{cls:>8} " + " ".join(f"{x:>5}" for x in m[i]))
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration-s", type=float, default=30.0, help="seconds per ride")
    ap.add_argument("--seeds", type=int, default=2, help="road seeds per class and speed")
    args = ap.parse_args()
    vehicle = default_vehicle()
    t0 = time.perf_counter()
    for fs in (200.0, 100.0):
        rows = stationary_sweep(vehicle, vehicle, CLASSES, args.duration_s, args.seeds, fs)
        acc = np.mean(rows[:, 0] == rows[:, 1])
        ae = rows[rows[:, 0] <= 4]
        print(f"\n== stationary roads, same model, {fs:.0f} Hz: accuracy A-E "
              f"{np.mean(ae[:, 0] == ae[:, 1]):.4f}, A-H {acc:.4f} ({len(rows)} s)")
        print(confusion(rows))
        err = rows[:, 3][np.isfinite(rows[:, 3])]
        print(f"G_d(n0) estimate over the class centre: mean {np.mean(err):+.4f} decade, "
              f"rms {np.sqrt(np.mean(err**2)):.4f}; per speed bin (mean, decades):")
        print("  " + "  ".join(f"{v:>5.0f}" for v in SPEEDS))
        print("  " + "  ".join(f"{np.nanmean(rows[rows[:, 2] == v, 3]):+.3f}" for v in SPEEDS))
        print("accuracy per speed bin (A-E):")
        print("  " + "  ".join(f"{v:>4.0f}" for v in SPEEDS))
        print("  " + "  ".join(f"{np.mean(ae[ae[:, 2] == v, 0] == ae[ae[:, 2] == v, 1]):.2f}"
                               for v in SPEEDS))
    print("\n== model mismatch (simulation vehicle differs, classifier uses the default), "
          "200 Hz, A-E")
    for name, sim in mismatched_vehicles(vehicle).items():
        rows = stationary_sweep(vehicle, sim, CLASSES[:5], args.duration_s / 2, 1, 200.0)
        per_v = [np.mean(rows[rows[:, 2] == v, 0] == rows[rows[:, 2] == v, 1]) for v in SPEEDS]
        print(f"  {name:>13}: {np.mean(rows[:, 0] == rows[:, 1]):.4f}  "
              f"(worst speed bin {min(per_v):.2f} at {SPEEDS[int(np.argmin(per_v))]:.0f} m/s)")
    print("\n== piecewise roads (50-500 m segments A-E), accelerating and braking, 200 Hz")
    good = total = 0
    for seed in range(4):
        rng = np.random.default_rng(seed)
        speed = random_speed_profile(rng, 600.0)
        need, segs, s = float(np.sum(speed)) / 1000 + 50, [], 0.0
        while s < need:
            length = float(rng.uniform(50, 500))
            segs.append((length, "ABCDE"[int(rng.integers(5))]))
            s += length
        ride = simulate_ride(vehicle, piecewise_road(segs, seed=seed), speed, seed=seed)
        r = classify_roughness(vehicle, 200.0, ride.speed_mps, ride.susp_front_m,
                               ride.susp_rear_m)
        ends = np.cumsum([x[0] for x in segs])[:-1]
        tc = np.interp(ends, ride.distance_m + vehicle.wheelbase_m, ride.t_s, right=np.inf)
        k = np.arange(len(r))
        far = np.all((k[:, None] + 1 < tc - 2.0) | (k[:, None] > tc + 2.0), axis=1)
        sel = far & interior(len(r)) & (ride.true_class[: len(r)] >= 0)
        good += int(np.sum(r.class_index[sel] == ride.true_class[: len(r)][sel]))
        total += int(sel.sum())
    print(f"  accuracy outside 2 s of each class change: {good / total:.4f} ({total} s)")
    nonlinear_dampers()
    print(f"\n(total {time.perf_counter() - t0:.0f} s)")


def _least_squares_nspm(curve) -> float:
    """The line through the origin closest to a damper table over +-1 m/s."""
    v = np.linspace(-1.0, 1.0, 2001)
    return float(np.sum(curve.force_at(v) * v) / np.sum(v * v))


def nonlinear_dampers() -> None:
    from onboard.roughness import RoughnessConfig
    from replay.loads import LoadModel
    from replay.loads.sensor_rides import MOTORCYCLE_DAMPERS, mixed_road_ride

    config = RoughnessConfig(sensor_noise_m=1e-3 / np.sqrt(12.0))
    print("\n== nonlinear dampers: replay's load model, 50 Hz, 1 mm, 10 Hz speed message "
          "(seconds outside 3 s of a class change)")
    print(f"  {'ride':>22} {'seconds':>7} {'tables':>7} {'slope@0':>8} {'lsq +-1':>8}")
    totals = np.zeros((3, 2))
    for seed, (name, (front, rear)) in enumerate(MOTORCYCLE_DAMPERS.items()):
        vehicle = default_vehicle().replace(damper_front=front, damper_rear=rear)
        ride = mixed_road_ride(LoadModel.default(vehicle), seed=seed)
        variants = (vehicle,
                    vehicle.replace(damper_front=None, damper_rear=None,
                                    front_damping_nspm=float(front.equivalent_damping_nspm(0.0)),
                                    rear_damping_nspm=float(rear.equivalent_damping_nspm(0.0))),
                    vehicle.replace(damper_front=None, damper_rear=None,
                                    front_damping_nspm=_least_squares_nspm(front),
                                    rear_damping_nspm=_least_squares_nspm(rear)))
        row = []
        for i, veh in enumerate(variants):
            r = classify_roughness(veh, 50.0, ride.speed_mps, ride.susp_front_m,
                                   ride.susp_rear_m, config)
            n = len(r)
            k = np.arange(n)
            sel = ~ride.near_change[:n] & (k >= 3) & (k < n - 3)
            ok = int(np.sum(r.class_index[sel] == ride.true_class[:n][sel]))
            totals[i] += (ok, sel.sum())
            row.append(ok / sel.sum())
        print(f"  {name:>22} {int(sel.sum()):>7} " + " ".join(f"{x:>8.3f}" for x in row))
    print(f"  {'overall':>22} {int(totals[0, 1]):>7} "
          + " ".join(f"{a / b:>8.3f}" for a, b in totals))


if __name__ == "__main__":
    main()
