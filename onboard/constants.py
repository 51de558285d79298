"""Physical constants and conventions every package shares, each defined once.

- :data:`G_MPS2`: standard gravity, m/s^2 (ISO 80000-3). The thesis' lateral
  axis uses the rounded 9.81 on purpose (:data:`onboard.histograms.LATERAL_AXIS_G_MPS2`,
  so the histogram's rows match its tables); everything physical uses this.
- :data:`STANDSTILL_MPS`: below this speed, m/s, the motorcycle stands still:
  no speed bin, no roughness class (docs/architecture.md §3.4; thesis speed
  bins start at 5 m/s with edges 2.5 m/s below the centres).

No imports: cheap to load from any layer.
"""

from __future__ import annotations

__all__ = ["G_MPS2", "STANDSTILL_MPS"]

#: Standard gravity, m/s^2.
G_MPS2 = 9.80665
#: Speeds below this (m/s) are standstill.
STANDSTILL_MPS = 2.5
