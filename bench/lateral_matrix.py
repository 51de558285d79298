"""Wall time of the full lateral matrix set (issue 20): 78 cells x 5 seeds.

Goal: at most 60 s on 2 cores with ``--executor local:2`` (uncached). The peer
measured in the same run is the vertical set's first class row (12 cells x 5
seeds) serially, so a loaded machine shows in both figures. Also prints the
plausibility figures of the F_y front median matrix (rows and columns rising,
the spread of the 1 g diagonal) on the default road (class A).

Run: .venv/bin/python bench/lateral_matrix.py [--executor local:2] [--seeds 5]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from onboard.histograms import lateral_valid_cells
from replay.executor import open_executor
from replay.loads import load_model
from replay.loads.matrix import MatrixSettings, build_matrix_set, simulate_cell


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--executor", default="local:2")
    ap.add_argument("--seeds", type=int, default=5)
    args = ap.parse_args()
    model = load_model(None)
    settings = MatrixSettings(seeds=args.seeds)
    t0 = time.perf_counter()
    with open_executor(args.executor) as ex:
        built = build_matrix_set(model, settings, executor=ex, cache_dir=None, kind="lateral")
    lateral_s = time.perf_counter() - t0
    n = int(lateral_valid_cells().sum())
    t0 = time.perf_counter()
    for v in (5.0 * k for k in range(1, 13)):
        for seed in range(args.seeds):
            simulate_cell(model, 0, v, seed, settings)
    peer_s = time.perf_counter() - t0
    print(f"lateral set: {n} cells x {args.seeds} seeds, 6 loads, {args.executor}: "
          f"{lateral_s:.1f} s (goal <= 60 s on 2 cores)")
    print(f"peer, same run: vertical class A row, 12 cells x {args.seeds} seeds, serial: "
          f"{peer_s:.1f} s")
    a = built.matrices["fy_front_n"]["median"].values_array()
    valid = lateral_valid_cells()
    falls = sum(1 for i in range(12) for j in range(11)
                if valid[i, j + 1] and a[i, j + 1] < a[i, j])
    falls += sum(1 for i in range(1, 12) for j in range(12)
                 if valid[i - 1, j] and valid[i, j] and a[i - 1, j] < a[i, j])
    diag = np.array([a[i, i] for i in range(12)])
    print(f"fy_front_n median, road A: {falls} falls along rows/columns; 1 g diagonal "
          f"max/min {diag.max() / diag.min():.2f} (rises with speed: roughness)")


if __name__ == "__main__":
    main()
