"""Compact per-customer cells: exact round trip, bulk decoding."""

from __future__ import annotations

import numpy as np
import pytest

from fleet import cells


def test_round_trip_keeps_only_non_empty_cells() -> None:
    rng = np.random.default_rng(1)
    n = np.zeros(cells.N_CELLS, dtype=np.int64)
    d = np.zeros(cells.N_CELLS)
    idx = rng.choice(cells.N_CELLS, 20, replace=False)
    n[idx] = rng.integers(1, 10**6, 20)
    d[idx] = rng.random(20) * 1e5
    blob = cells.encode(n, d)
    assert len(blob) == 20 * cells.CELL_DTYPE.itemsize == 280
    n2, d2 = cells.decode(blob)
    assert np.array_equal(n, n2) and np.array_equal(d, d2)  # bit-exact
    assert cells.decode(b"")[0].sum() == 0


def test_bad_input_is_refused() -> None:
    with pytest.raises(ValueError, match="373"):
        cells.encode(np.zeros(10), np.zeros(10))
    with pytest.raises(ValueError, match="2\\*\\*32"):
        cells.encode(np.full(cells.N_CELLS, -1), np.zeros(cells.N_CELLS))
