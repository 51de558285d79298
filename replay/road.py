"""Roads of replay's tracks: settings, a streamed generator, the lateral grid (thesis 4.2.3).

The ISO 8608 synthesis itself (sine superposition, inverse FFT, classes
along the road and their blending) is :mod:`onboard.simulation.road`, the one
generator of the project; this module chooses among its methods for a track
and streams the result:

- :class:`RoadSettings`: method (``"sines"``, the thesis' 1,000 equally
  spaced lines evaluated by chirp-z, or ``"fft"``, one line per FFT bin),
  band (default 0.011-2.83 cycles/m, thesis Eq. 4.3), amplitude
  (``"one-sided"``, or ``"thesis"`` for Eq. 4.5, docs/architecture.md §3.3),
  blend length at class changes and grid spacing.
- :class:`RoadGenerator`: the elevation of a :class:`ClassLayout` sample by
  sample or in blocks, the same values whatever the blocks.

Lateral dimension: the same profile across the width (:func:`lateral_grid_m`).
A single-track vehicle runs on one line, and the thesis gives no coherence
model for a 2-D field.

``ClassLayout`` is re-exported here because a :class:`RoadGenerator` takes one
(docs/api.md builds a road from ``replay.road``).

Imports numpy and :mod:`onboard.simulation.road`, :mod:`onboard.errors`.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass, field

import numpy as np

from onboard.errors import ConfigError
from onboard.simulation.road import (
    AMPLITUDES,
    DEFAULT_BAND_CPM,
    DEFAULT_BLEND_M,
    DEFAULT_SINES,
    ClassLayout,
    SineSpectrum,
    amplitude_factor,
    check_band,
    fft_road_m,
    iso_sines,
    log_amplitude,
    sine_sum_grid_m,
)

__all__ = [
    "AMPLITUDES",
    "DEFAULT_BAND_CPM",
    "DEFAULT_BLEND_M",
    "DEFAULT_DS_M",
    "DEFAULT_SINES",
    "METHODS",
    "ClassLayout",
    "RoadGenerator",
    "RoadSettings",
    "lateral_grid_m",
    "lateral_positions_m",
]

#: Default grid spacing of generated profiles (and of the OpenCRG grid), m.
DEFAULT_DS_M = 0.05
#: ``"sines"``: thesis' equally spaced lines (streamed); ``"fft"``: one line per FFT bin.
METHODS: tuple[str, ...] = ("sines", "fft")


@dataclass(frozen=True)
class RoadSettings:
    """How a road is synthesised (see the module docstring).

    Attributes
    ----------
    method:
        ``"sines"`` (thesis, default) or ``"fft"``.
    n_min_cpm, n_max_cpm:
        Band of the synthetic PSD in cycles/m (default 0.011-2.83, thesis Eq. 4.3).
    sines:
        Number of lines of the ``"sines"`` method (default 1,000).
    amplitude:
        ``"one-sided"`` (default) or ``"thesis"`` (Eq. 4.5, half the PSD).
    blend_m:
        Transition length at class changes in m (default 5).
    ds_m:
        Grid spacing in m (default 0.05).
    """

    method: str = "sines"
    n_min_cpm: float = DEFAULT_BAND_CPM[0]
    n_max_cpm: float = DEFAULT_BAND_CPM[1]
    sines: int = DEFAULT_SINES
    amplitude: str = "one-sided"
    blend_m: float = DEFAULT_BLEND_M
    ds_m: float = DEFAULT_DS_M

    def __post_init__(self) -> None:
        if self.method not in METHODS:
            raise ConfigError(f"road method must be one of {', '.join(METHODS)}, "
                              f"got {self.method!r}")
        amplitude_factor(self.amplitude)
        check_band(self.n_min_cpm, self.n_max_cpm)
        if not (math.isfinite(self.ds_m) and self.ds_m > 0):
            raise ConfigError(f"road grid spacing must be positive (m), got {self.ds_m!r}")
        if self.n_max_cpm > 0.5 / self.ds_m:
            raise ConfigError(
                f"the road band reaches {self.n_max_cpm} cycles/m, above the Nyquist frequency "
                f"{0.5 / self.ds_m:g} cycles/m of a {self.ds_m} m grid: use a finer grid "
                "or a lower n_max")
        if int(self.sines) != self.sines or self.sines < 2:
            raise ConfigError(f"the number of sines must be an integer >= 2, got {self.sines!r}")
        if not (math.isfinite(self.blend_m) and self.blend_m >= 0):
            raise ConfigError(f"blend_m must be a non-negative length in m, got {self.blend_m!r}")


@dataclass(eq=False)
class RoadGenerator:
    """The elevation of a road of given classes, sample by sample or in blocks.

    Samples are at ``s = k ds`` for ``k = 0 .. n_points - 1`` (the last one at
    or before the road's end). ``chunk(start, count)`` gives the same values
    (to rounding, 1e-12 of the amplitude) whatever blocks they are asked in.
    The ``"sines"`` method needs memory for one block only; ``"fft"`` keeps
    the unit road (8 bytes per sample) after the first call.
    """

    layout: ClassLayout
    settings: RoadSettings = field(default_factory=RoadSettings)
    seed: int = 0
    _unit: np.ndarray | None = field(default=None, init=False, repr=False)
    _spectrum: SineSpectrum | None = field(default=None, init=False, repr=False)

    @property
    def ds_m(self) -> float:
        """Grid spacing in m."""
        return self.settings.ds_m

    @property
    def n_points(self) -> int:
        """Number of samples."""
        return math.floor(self.layout.length_m / self.ds_m + 1e-9) + 1

    def unit_chunk(self, start: int, count: int) -> np.ndarray:
        """The stationary road with ``G_d(n0) = 1`` m^3 at samples ``start .. start+count-1``."""
        cfg = self.settings
        if cfg.method == "sines":
            if self._spectrum is None:
                self._spectrum = iso_sines(1.0, n_min_cpm=cfg.n_min_cpm, n_max_cpm=cfg.n_max_cpm,
                                           count=cfg.sines, seed=self.seed,
                                           amplitude=cfg.amplitude)
            return sine_sum_grid_m(self._spectrum, start * cfg.ds_m, cfg.ds_m, count)
        if self._unit is None:
            self._unit = fft_road_m(self.n_points, cfg.ds_m, 1.0, n_min_cpm=cfg.n_min_cpm,
                                    n_max_cpm=cfg.n_max_cpm, seed=self.seed,
                                    amplitude=cfg.amplitude)
        return self._unit[start : start + count].copy()

    def chunk(self, start: int, count: int) -> np.ndarray:
        """Elevation in m at samples ``start .. start + count - 1`` (clipped to the road)."""
        start = int(start)
        count = max(0, min(int(count), self.n_points - start))
        s = (start + np.arange(count)) * self.ds_m
        scale = np.exp(log_amplitude(self.layout, s, self.settings.blend_m))
        return self.unit_chunk(start, count) * scale

    def chunks(self, size: int = 1 << 20) -> Iterator[tuple[int, np.ndarray]]:
        """``(start, elevation_m)`` blocks of ``size`` samples covering the road."""
        for start in range(0, self.n_points, int(size)):
            yield start, self.chunk(start, size)

    def elevation_m(self) -> np.ndarray:
        """The whole profile in m, shape (n_points,)."""
        return self.chunk(0, self.n_points)


def lateral_positions_m(width_m: float, lines: int = 3) -> np.ndarray:
    """Lateral positions (m, positive to the left) of ``lines`` long sections across ``width_m``."""
    if not (math.isfinite(width_m) and width_m > 0):
        raise ConfigError(f"road width must be a positive number of metres, got {width_m!r}")
    if int(lines) != lines or lines < 2:
        raise ConfigError(f"a road needs at least 2 long sections across, got {lines!r}")
    return np.linspace(-0.5 * width_m, 0.5 * width_m, int(lines))


def lateral_grid_m(z_m: np.ndarray, v_m: np.ndarray) -> np.ndarray:
    """Elevation grid (nu, nv) in m: the same profile on every long section."""
    z = np.asarray(z_m, dtype=np.float64)
    return np.repeat(z[:, np.newaxis], np.asarray(v_m).size, axis=1)
