"""The limits onboard puts on its input, in one place (no imports, cheap to load).

Each limit keeps memory and time bounded by the data and refuses what no
motorcycle log can be; the modules that apply them say how:

- :data:`MAX_FS_HZ`: highest resampling rate (:mod:`onboard.resample`).
- :data:`MAX_TIME_S`: largest magnitude of a time stamp in s
  (:mod:`onboard.resample`, :mod:`onboard.rides`).
- :data:`RIDE_GAP_S`: default gap that ends a ride (:mod:`onboard.rides`).
- :data:`MAX_WINDOW_S`: longest roughness analysis window
  (:mod:`onboard.roughness`).
- :data:`CLASSIFY_WINDOW_S`, :data:`CURVE_ENTER_DEG`, :data:`CURVE_EXIT_DEG`:
  ``onboard classify``'s defaults, which the demo's classify step uses too.
"""

from __future__ import annotations

__all__ = ["MAX_FS_HZ", "MAX_TIME_S", "MAX_WINDOW_S", "RIDE_GAP_S"]

#: Highest resampling rate, Hz. A CAN bus at 1 Mbit/s carries at most about
#: 8,000 frames/s, and suspension sensors are sampled at 1 kHz or less.
MAX_FS_HZ = 10_000.0
#: Largest magnitude of a time stamp, s: the Unix time of 2100-01-01. No time
#: in s is larger, and up to it float64 resolves 0.5 us, far finer than the grid.
MAX_TIME_S = 4_102_444_800.0
#: Default ride gap, s: no data for longer than this ends a ride. Five minutes,
#: as ``onboard run --standstill-end-s``: about a stop at a fuel station; a gap
#: inside a ride costs one (unclassified) record per second.
RIDE_GAP_S = 300.0
#: Longest roughness analysis window, s: 5 min resolve the lowest ISO octave
#: band (1/128 cycles/m) with several spectral lines even at walking pace.
MAX_WINDOW_S = 300.0

#: ``onboard classify --window-s`` default: the analysis window, s.
CLASSIFY_WINDOW_S = 4.0
#: ``onboard classify --curve-enter-deg`` default: lean a curve must reach, deg.
CURVE_ENTER_DEG = 10.0
#: ``onboard classify --curve-exit-deg`` default: lean below which a curve ends, deg.
CURVE_EXIT_DEG = 6.0
