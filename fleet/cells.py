"""Compact storage of a customer's summed histograms: only the non-empty cells.

The three histograms of a customer (8 x 12 vertical, 12 x 12 lateral, 11 x
12 longitudinal) are 372 cells in one index space: vertical cell ``i * 12 +
j`` is 0..95, lateral cell ``96 + i * 12 + j`` is 96..239, longitudinal cell
``240 + i * 12 + j`` is 240..371. Cell 372
(:data:`UNMEASURED_LONGITUDINAL_CELL`) holds the seconds (and distance) of
riding, at 2.5 m/s or more, of the customer's logs that have no
longitudinal histogram (written before motoprofile measured it): a
longitudinal ranking reports them as uncovered, never as zero damage. A
real customer touches a few dozen cells (thesis Table 4.8 has 20 of 96), so
the aggregate is stored as packed records ``(cell uint16, seconds uint32,
distance_m float64)`` of the non-empty cells only: a few hundred bytes
instead of 5 kB, and a ranking over a million customers reads all of them
with one ``np.frombuffer`` as a sparse matrix
(:func:`fleet.services.ranking.score_cells`). A blob stored before the
longitudinal cells existed decodes unchanged (its cells are below 240).

Pure functions over bytes and numpy arrays; imports numpy and
:mod:`onboard.histograms` only.
"""

from __future__ import annotations

import numpy as np

from onboard.histograms import (
    LATERAL_ROWS_1PM,
    LONGITUDINAL_ROWS_MPS2,
    ROAD_CLASSES,
    SPEED_BINS_MPS,
)

__all__ = [
    "CELL_DTYPE",
    "LATERAL_CELLS",
    "LONGITUDINAL_CELLS",
    "MAX_COUNT_S",
    "N_CELLS",
    "UNMEASURED_LONGITUDINAL_CELL",
    "VERTICAL_CELLS",
    "decode",
    "encode",
    "offset_of",
]

_N_SPEED = len(SPEED_BINS_MPS)
VERTICAL_CELLS = len(ROAD_CLASSES) * _N_SPEED
"""96 vertical cells, indices 0..95."""
LATERAL_CELLS = len(LATERAL_ROWS_1PM) * _N_SPEED
"""144 lateral cells, indices 96..239."""
LONGITUDINAL_CELLS = len(LONGITUDINAL_ROWS_MPS2) * _N_SPEED
"""132 longitudinal cells, indices 240..371."""
UNMEASURED_LONGITUDINAL_CELL = VERTICAL_CELLS + LATERAL_CELLS + LONGITUDINAL_CELLS
"""Index 372: riding seconds of logs without a longitudinal histogram (see the docstring)."""
N_CELLS = UNMEASURED_LONGITUDINAL_CELL + 1
_OFFSETS = {"vertical": 0, "lateral": VERTICAL_CELLS,
            "longitudinal": VERTICAL_CELLS + LATERAL_CELLS}
CELL_DTYPE = np.dtype([("cell", "<u2"), ("n", "<u4"), ("d", "<f8")])
"""One stored cell: index, seconds, distance in m (14 bytes, packed)."""
MAX_COUNT_S = int(np.iinfo(np.uint32).max)
"""Most seconds one stored cell holds (2**32 - 1 s, 136 years)."""


def offset_of(kind: str) -> int:
    """Index of the first cell of histogram ``kind`` (vertical, lateral, longitudinal)."""
    return _OFFSETS[kind]


def encode(counts_s: np.ndarray, distance_m: np.ndarray) -> bytes:
    """Pack dense per-cell seconds and distances (length :data:`N_CELLS`) as bytes.

    Raises ``ValueError`` if a count does not fit in 32 bits (136 years of
    riding in one cell) or is negative: the caller has a bug.
    """
    n = np.asarray(counts_s, dtype=np.int64).ravel()
    d = np.asarray(distance_m, dtype=np.float64).ravel()
    if n.size != N_CELLS or d.size != N_CELLS:
        raise ValueError(f"need {N_CELLS} cells, got {n.size} counts and {d.size} distances")
    if n.min(initial=0) < 0 or n.max(initial=0) > MAX_COUNT_S:
        raise ValueError("cell counts must be in 0 .. 2**32 - 1 seconds")
    keep = np.flatnonzero((n != 0) | (d != 0.0))
    out = np.empty(keep.size, dtype=CELL_DTYPE)
    out["cell"], out["n"], out["d"] = keep, n[keep], d[keep]
    return out.tobytes()


def decode(blob: bytes) -> tuple[np.ndarray, np.ndarray]:
    """Dense seconds (int64) and distances in m (float64), each of length :data:`N_CELLS`."""
    rec = np.frombuffer(blob, dtype=CELL_DTYPE)
    n = np.zeros(N_CELLS, dtype=np.int64)
    d = np.zeros(N_CELLS, dtype=np.float64)
    n[rec["cell"]] = rec["n"]
    d[rec["cell"]] = rec["d"]
    return n, d
