"""The speed-profile CSV of docs/architecture.md §4.12.

Header ``t_s,s_m,speed_mps,accel_lon_mps2,accel_lat_mps2,curvature_1pm,class``;
one row per sample of a :class:`replay.speed.TimeSeries` (10 Hz by default):
time in s (0.1 ms), distance in m (mm), speed in m/s, longitudinal and
lateral acceleration in m/s^2 (lateral signed like the curvature: positive
in left turns), signed curvature in 1/m (positive left, 7 significant
digits) and the ISO 8608 class letter at that point.

Imports numpy, :mod:`onboard.iso8608` and :mod:`replay.speed`.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from onboard.iso8608 import CLASSES
from replay.speed import TimeSeries

__all__ = ["SPEED_CSV_HEADER", "format_speed_csv", "write_speed_csv"]

SPEED_CSV_HEADER = "t_s,s_m,speed_mps,accel_lon_mps2,accel_lat_mps2,curvature_1pm,class"
_ROW = "%.4f,%.3f,%.4f,%.4f,%.4f,%.7g,%s\n"
_BLOCK = 50_000  # rows formatted at once: one %-format over a block is the fastest way in Python


def format_speed_csv(ts: TimeSeries) -> bytes:
    """The CSV text of a time series, as bytes (header and one row per sample)."""
    n = ts.t_s.size
    table = np.empty((n, 7), dtype=object)
    for k, col in enumerate((ts.t_s, ts.s_m, ts.speed_mps, ts.accel_lon_mps2, ts.accel_lat_mps2,
                             ts.curvature_1pm)):
        table[:, k] = col
    table[:, 6] = np.asarray(CLASSES)[ts.class_index]
    parts = [SPEED_CSV_HEADER + "\n"]
    for k in range(0, n, _BLOCK):
        block = table[k : k + _BLOCK]
        parts.append((_ROW * block.shape[0]) % tuple(block.ravel().tolist()))
    return "".join(parts).encode("ascii")


def write_speed_csv(path: str | os.PathLike[str], ts: TimeSeries) -> Path:
    """Write the CSV of a time series."""
    p = Path(path)
    p.write_bytes(format_speed_csv(ts))
    return p
