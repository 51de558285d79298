"""Test helpers for onboard: hostile inputs made from good ones, a PSD check of roads.

Only for ``tests/`` and ``bench/``; production code imports nothing from
here (an import-linter contract, docs/architecture.md §2.1). The ride
simulator that tests use too is :mod:`onboard.simulation`.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np

from onboard.iso8608 import BAND_CENTRES_CPM, gd_m3, smooth_octave_bands
from onboard.profile import profile_psd

__all__ = ["octave_deviation_log10", "retimed_csv"]


def octave_deviation_log10(z_m: np.ndarray, ds_m: float, gd_n0_m3: float,
                           band_cpm: tuple[float, float], min_bands: int) -> np.ndarray:
    """log10(smoothed Welch PSD / G_d) of a profile at the octave centres whose
    smoothing support (``n_c / 2 .. 2 n_c``) lies inside the generated band (the
    others see no or half their content); at least ``min_bands`` of them."""
    n, psd = profile_psd(z_m, ds_m)
    smoothed, _ = smooth_octave_bands(n[1:], psd[1:])
    inside = (BAND_CENTRES_CPM / 2 >= band_cpm[0]) & (BAND_CENTRES_CPM * 2 <= band_cpm[1])
    assert inside.sum() >= min_bands
    return np.log10(smoothed[inside] / gd_m3(BAND_CENTRES_CPM[inside], gd_n0_m3))


def retimed_csv(src: str | Path, dst: str | Path,
                new_t_s: Callable[[int, float], float]) -> Path:
    """Copy a decoded-signal CSV with ``t_s`` of data row ``i`` (0-based) replaced by
    ``new_t_s(i, t_s)``: a log in another time unit, with a glitch or a gap.

    For tests and benchmarks of hostile time columns; the other cells are
    copied as text.
    """
    lines = Path(src).read_text(encoding="utf-8").splitlines()
    out = [lines[0]]
    for i, line in enumerate(lines[1:]):
        cells = line.split(",")
        cells[0] = repr(new_t_s(i, float(cells[0])))
        out.append(",".join(cells))
    path = Path(dst)
    path.write_text("\n".join(out) + "\n", encoding="utf-8")
    return path
