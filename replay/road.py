"""Vertical road profile: ISO 8608 roads by sine superposition (thesis Section 4.2.3).

Everything here is a pure function of numpy arrays; elevations in m,
distances in m, spatial frequencies in cycles/m, one-sided PSDs in m^3.

Sine superposition (thesis Eq. 4.4-4.8)
---------------------------------------
``z(s) = sum_i A_i sin(2 pi n_i s + phi_i)`` with ``I`` lines
``n_i = n_1 + (i - 1) dn`` equally spaced over ``[n_1, n_I]`` (default 1,000
lines over 0.011-2.83 cycles/m, as in the thesis) and phases uniform in
``[0, 2 pi)`` drawn from a seeded generator. The amplitude is
``A_i = sqrt(2 G_d(n_i) dn)`` (:data:`ONE_SIDED`), which makes ``G_d`` the
road's one-sided PSD (docs/architecture.md §3.3). The thesis' Eq. 4.5 omits the 2
(``amplitude="thesis"``): such a road has half the PSD and lies on the lower
boundary of its class.

Equally spaced lines make the complex envelope of the sum periodic with
period ``1/dn`` (354 m for the thesis' lines): a long road made with the
thesis' settings repeats its local spectrum every 354 m. Use more lines or
the FFT generator where that matters.

Two evaluators of the same sum and one generator with the same PSD:

- :func:`sine_sum_m`: the plain sum at any points (the reference; cost
  ``I`` sines per point).
- :func:`sine_sum_grid_m`: the same sum on a uniform grid, exact to
  rounding, as a chirp-z transform (Bluestein's FFT) per block of samples:
  ``z_k = Im(exp(j 2 pi n_1 s_k) sum_i c_i w^(i k))`` with
  ``c_i = A_i exp(j phi_i)`` and ``w = exp(j 2 pi dn ds)``. Any block can be
  computed on its own, so long roads are streamed with bounded memory.
- :func:`fft_road_m`: the lines ``n_i = i / L`` of the grid's FFT length
  ``L`` inside the band, each with ``A_i = sqrt(2 G_d(n_i) / L)``: the same PSD
  with one line per FFT bin, so the road does not repeat within its length;
  one inverse real FFT of the whole road (memory grows with the length).

Classes along the road, joined without steps
--------------------------------------------
A class changes only ``G_d(n0)`` (the waviness is 2 for every class), so a
road of several classes is one stationary unit road ``u(s)`` with
``G_d(n0) = 1`` m^3 times a scale: ``z(s) = exp(a(s)) u(s)`` with
``a = ln sqrt(G_d(n0))`` of the class at ``s``. At each class change ``a``
moves smoothly over ``blend_m`` metres centred on the change, along the
integral of a Hann window: ``a(s) = a_0 + sum_j D_j H((s - b_j)/blend_m)``,
``H(x) = x + 1/2 + sin(2 pi x) / (2 pi)`` on ``|x| <= 1/2`` (0 before, 1
after), ``D_j`` the jump of ``a`` at boundary ``b_j``. Transitions of short
segments simply overlap. So ``z`` and its slope are continuous, and the slope
is bounded: ``|dz/ds| <= exp(a) (|du/ds| + |u| * 2 sum|D_j| / blend_m)`` with
the sum over the changes within ``blend_m / 2``; one class step (``D = ln 2``)
over the default 5 m adds at most ``0.28 |z|`` per metre. Away from changes
the road is exactly the stationary road of its class.

Lateral dimension: the same profile across the width (:func:`lateral_grid_m`).
A single-track vehicle runs on one line, and the thesis gives no coherence
model for a 2-D field.

Imports numpy, scipy, :mod:`onboard.iso8608` and :mod:`onboard.errors`.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from scipy.fft import next_fast_len
from scipy.signal import CZT

from onboard.errors import ConfigError
from onboard.iso8608 import CLASSES, gd_m3, gd_n0_m3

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
    "SineSpectrum",
    "fft_road_m",
    "fft_spectrum",
    "iso_sines",
    "lateral_grid_m",
    "lateral_positions_m",
    "log_amplitude",
    "sine_sum_grid_m",
    "sine_sum_m",
    "sorted_searchsorted",
]

#: Thesis Eq. 4.3/4.7: the band of the synthetic roads, cycles/m.
DEFAULT_BAND_CPM: tuple[float, float] = (0.011, 2.83)
#: Thesis Eq. 4.7: number of superposed sines.
DEFAULT_SINES = 1000
#: Length in m over which the amplitude moves from one class to the next.
DEFAULT_BLEND_M = 5.0
#: Default grid spacing of generated profiles (and of the OpenCRG grid), m.
DEFAULT_DS_M = 0.05
#: ``"one-sided"``: ``A = sqrt(2 G_d dn)`` (correct, default); ``"thesis"``: Eq. 4.5.
AMPLITUDES: tuple[str, ...] = ("one-sided", "thesis")
#: ``"sines"``: thesis' equally spaced lines (streamed); ``"fft"``: one line per FFT bin.
METHODS: tuple[str, ...] = ("sines", "fft")

_BLOCK = 1 << 15  # samples per chirp-z block: fastest on a laptop, and 256 kB per array
_DIRECT_BLOCK = 4096  # points per block of the plain sum (memory: block x lines)


def _amplitude_factor(amplitude: str) -> float:
    if amplitude not in AMPLITUDES:
        raise ConfigError(f"amplitude must be one of {', '.join(AMPLITUDES)}, got {amplitude!r}")
    return 2.0 if amplitude == "one-sided" else 1.0


def _check_band(n_min_cpm: float, n_max_cpm: float) -> None:
    if not (math.isfinite(n_min_cpm) and math.isfinite(n_max_cpm) and 0 < n_min_cpm < n_max_cpm):
        raise ConfigError(
            f"road band must satisfy 0 < n_min < n_max (cycles/m), got {n_min_cpm!r}..{n_max_cpm!r}"
        )


@dataclass(frozen=True, eq=False)
class SineSpectrum:
    """The lines of a sine superposition ``z(s) = sum A_i sin(2 pi n_i s + phi_i)``.

    Attributes
    ----------
    n_cpm:
        Spatial frequencies in cycles/m, ascending, shape (I,).
    amplitude_m:
        Amplitudes ``A_i`` in m.
    phase_rad:
        Phases ``phi_i`` in rad.
    """

    n_cpm: np.ndarray
    amplitude_m: np.ndarray
    phase_rad: np.ndarray

    @property
    def dn_cpm(self) -> float:
        """Line spacing in cycles/m (of equally spaced lines)."""
        return float((self.n_cpm[-1] - self.n_cpm[0]) / max(self.n_cpm.size - 1, 1))

    def scaled(self, factor: float) -> SineSpectrum:
        """The same lines with every amplitude times ``factor``."""
        return SineSpectrum(self.n_cpm, self.amplitude_m * factor, self.phase_rad)


def iso_sines(gd_n0_m3: float = 1.0, *, n_min_cpm: float = DEFAULT_BAND_CPM[0],
              n_max_cpm: float = DEFAULT_BAND_CPM[1], count: int = DEFAULT_SINES,
              seed: int = 0, amplitude: str = "one-sided") -> SineSpectrum:
    """Thesis Eq. 4.5-4.8: ``count`` lines equally spaced over ``[n_min, n_max]``.

    ``A_i = sqrt(k G_d(n_i) dn)`` with ``G_d(n) = gd_n0_m3 (n / 0.1)^-2`` m^3,
    ``k = 2`` for ``amplitude="one-sided"`` and 1 for ``"thesis"``; phases
    from ``numpy.random.default_rng(seed)``, uniform in ``[0, 2 pi)``.
    """
    factor = _amplitude_factor(amplitude)
    _check_band(n_min_cpm, n_max_cpm)
    if int(count) != count or count < 2:
        raise ConfigError(f"the number of sines must be an integer >= 2, got {count!r}")
    if not (math.isfinite(gd_n0_m3) and gd_n0_m3 >= 0):
        raise ConfigError(f"G_d(n0) must be a non-negative number of m^3, got {gd_n0_m3!r}")
    count = int(count)
    dn = (n_max_cpm - n_min_cpm) / (count - 1)
    n = n_min_cpm + dn * np.arange(count)
    amp = np.sqrt(factor * gd_m3(n, gd_n0_m3) * dn)
    phase = np.random.default_rng(seed).uniform(0.0, 2.0 * np.pi, count)
    return SineSpectrum(n, amp, phase)


def sine_sum_m(spectrum: SineSpectrum, s_m: np.ndarray) -> np.ndarray:
    """The plain sum ``sum_i A_i sin(2 pi n_i s + phi_i)`` in m at distances ``s_m`` (m).

    Costs one sine per line and point; blocks of points keep the memory at
    about ``4096 x I`` doubles.
    """
    s = np.asarray(s_m, dtype=np.float64)
    flat = s.ravel()
    out = np.empty(flat.size)
    two_pi_n = 2.0 * np.pi * spectrum.n_cpm
    for k in range(0, flat.size, _DIRECT_BLOCK):
        part = flat[k : k + _DIRECT_BLOCK]
        out[k : k + part.size] = np.sin(np.outer(part, two_pi_n) + spectrum.phase_rad) @ (
            spectrum.amplitude_m
        )
    return out.reshape(s.shape)


def _uniform(n_cpm: np.ndarray) -> bool:
    if n_cpm.size < 2:
        return True
    steps = np.diff(n_cpm)
    return bool(np.max(np.abs(steps - steps.mean())) <= 1e-9 * (n_cpm[-1] - n_cpm[0]))


def sine_sum_grid_m(spectrum: SineSpectrum, start_m: float, ds_m: float, n: int,
                    block: int = _BLOCK) -> np.ndarray:
    """The sum of :func:`sine_sum_m` at ``s_k = start_m + k ds_m``, k = 0..n-1, by chirp-z.

    Exact to rounding (within 1e-10 of the amplitude sum) for equally
    spaced lines; each block of ``block`` samples is one chirp-z transform of
    length about ``block + I``, so 2 M samples of 1,000 lines take well under
    0.1 s. Raises :class:`ConfigError` for lines that are not equally spaced.
    """
    if not _uniform(spectrum.n_cpm):
        raise ConfigError("sine_sum_grid_m needs equally spaced lines; use sine_sum_m")
    if not (math.isfinite(ds_m) and ds_m > 0):
        raise ConfigError(f"ds_m must be a positive number of metres, got {ds_m!r}")
    n = int(n)
    out = np.empty(max(n, 0))
    if n <= 0:
        return out
    block = max(1, min(int(block), n))
    f = spectrum.n_cpm
    lines = f.size
    w = np.exp(2j * np.pi * spectrum.dn_cpm * ds_m)
    transform = _czt(lines, block, complex(w))
    k = np.arange(block)
    # exp(j 2 pi n_1 k ds): the carrier of the lowest line, reduced to whole cycles
    # first so that the phase stays exact far along the road.
    carrier = np.exp(2j * np.pi * np.mod(f[0] * ds_m * k, 1.0))
    start = float(start_m)
    for k0 in range(0, n, block):
        m = min(block, n - k0)
        s0 = start + k0 * ds_m
        c = spectrum.amplitude_m * np.exp(1j * (spectrum.phase_rad + 2.0 * np.pi * np.mod(f * s0,
                                                                                             1.0)))
        out[k0 : k0 + m] = np.imag(carrier[:m] * transform(c)[:m])
    return out


@functools.lru_cache(maxsize=8)
def _czt(lines: int, block: int, w: complex) -> CZT:
    """A chirp-z transform, cached: building one costs as much as a dozen calls."""
    return CZT(lines, block, w, 1.0)


def sorted_searchsorted(edges: np.ndarray, s: np.ndarray,
                        side: Literal["left", "right"] = "right") -> np.ndarray:
    """``np.searchsorted(edges, s, side)`` for ascending ``s``, in O(len(s) + len(edges)).

    Instead of a binary search per point, each edge inside ``s``'s range is
    located once in ``s`` and the counts are accumulated: several times faster
    for millions of points and thousands of edges.
    """
    if s.size == 0:
        return np.zeros(0, dtype=np.int64)
    lo = int(np.searchsorted(edges, s[0], side=side))
    hi = int(np.searchsorted(edges, s[-1], side=side))
    marks = np.zeros(s.size + 1, dtype=np.int64)
    # An edge e counts for the points with e <= s (side="right") or e < s ("left").
    at = np.searchsorted(s, edges[lo:hi], side="left" if side == "right" else "right")
    np.add.at(marks, at, 1)
    return lo + np.cumsum(marks[:-1])


def _fft_length(n_points: int) -> int:
    """An even FFT length >= n_points with small prime factors (fast FFTs)."""
    n = max(2, int(n_points))
    while True:
        n = next_fast_len(n, real=True)
        if n % 2 == 0:
            return n
        n += 1


def fft_spectrum(n_points: int, ds_m: float, gd_n0_m3: float = 1.0, *,
                 n_min_cpm: float = DEFAULT_BAND_CPM[0], n_max_cpm: float = DEFAULT_BAND_CPM[1],
                 seed: int = 0, amplitude: str = "one-sided") -> SineSpectrum:
    """The lines :func:`fft_road_m` sums: ``n_i = i / L`` inside the band, ``L = N ds``.

    ``N`` is the smallest even length >= ``n_points`` with small prime
    factors (so the FFT is fast); lines at 0 and at the Nyquist
    frequency are left out. ``A_i = sqrt(k G_d(n_i) / L)`` (k as in
    :func:`iso_sines`), phases from ``default_rng(seed)`` (one per FFT bin).
    """
    factor = _amplitude_factor(amplitude)
    _check_band(n_min_cpm, n_max_cpm)
    if not (math.isfinite(ds_m) and ds_m > 0):
        raise ConfigError(f"ds_m must be a positive number of metres, got {ds_m!r}")
    n_fft = _fft_length(n_points)
    length = n_fft * ds_m
    m = np.arange(n_fft // 2 + 1)
    n = m / length
    phase = np.random.default_rng(seed).uniform(0.0, 2.0 * np.pi, m.size)
    inside = (n >= n_min_cpm) & (n <= n_max_cpm) & (m > 0) & (m < n_fft // 2)
    amp = np.sqrt(factor * gd_m3(n[inside], gd_n0_m3) / length)
    return SineSpectrum(n[inside], amp, phase[inside])


def fft_road_m(n_points: int, ds_m: float, gd_n0_m3: float = 1.0, *,
               n_min_cpm: float = DEFAULT_BAND_CPM[0], n_max_cpm: float = DEFAULT_BAND_CPM[1],
               seed: int = 0, amplitude: str = "one-sided") -> np.ndarray:
    """A stationary ISO 8608 road of ``n_points`` samples ``ds_m`` apart, in m.

    The sine sum over the lines of :func:`fft_spectrum` (same PSD as
    :func:`iso_sines`' lines) evaluated at ``s = k ds`` by one inverse real
    FFT.
    """
    spec = fft_spectrum(n_points, ds_m, gd_n0_m3, n_min_cpm=n_min_cpm, n_max_cpm=n_max_cpm,
                        seed=seed, amplitude=amplitude)
    n_fft = _fft_length(n_points)
    bins = np.rint(spec.n_cpm * n_fft * ds_m).astype(np.int64)
    x = np.zeros(n_fft // 2 + 1, dtype=np.complex128)
    # sin(t + phi) = Re(exp(j (t + phi - pi/2))); irfft(X)[k] = (2/N) Re sum X_m e^{j 2 pi m k/N}.
    x[bins] = 0.5 * n_fft * spec.amplitude_m * np.exp(1j * (spec.phase_rad - 0.5 * np.pi))
    return np.fft.irfft(x, n=n_fft)[: int(n_points)]


@dataclass(frozen=True, eq=False)
class ClassLayout:
    """ISO 8608 classes along a road: segment k spans ``boundaries_m[k]..boundaries_m[k+1]``.

    Attributes
    ----------
    boundaries_m:
        Segment boundaries in m from the road's start, strictly increasing,
        starting at 0, shape (K + 1,).
    class_index:
        Class 0..7 (A..H) of each segment, shape (K,), no two neighbours equal
        required (equal neighbours are simply one longer segment).
    """

    boundaries_m: np.ndarray
    class_index: np.ndarray

    def __post_init__(self) -> None:
        b = np.asarray(self.boundaries_m, dtype=np.float64)
        c = np.asarray(self.class_index, dtype=np.int64)
        if b.ndim != 1 or c.ndim != 1 or b.size != c.size + 1 or c.size == 0:
            raise ConfigError("a class layout needs K >= 1 classes and K + 1 boundaries")
        if not (np.all(np.isfinite(b)) and b[0] == 0.0 and np.all(np.diff(b) > 0)):
            raise ConfigError("class layout boundaries must start at 0 m and strictly increase")
        if np.any((c < 0) | (c >= len(CLASSES))):
            raise ConfigError("class layout classes must be indices 0..7 (A..H)")
        object.__setattr__(self, "boundaries_m", b)
        object.__setattr__(self, "class_index", c)

    @classmethod
    def uniform(cls, road_class: str | int, length_m: float) -> ClassLayout:
        """One class over ``length_m``."""
        k = CLASSES.index(road_class) if isinstance(road_class, str) else int(road_class)
        return cls(np.array([0.0, float(length_m)]), np.array([k]))

    @property
    def length_m(self) -> float:
        """Road length in m."""
        return float(self.boundaries_m[-1])

    def segment_at(self, s_m: np.ndarray) -> np.ndarray:
        """Index of the segment holding each distance (segments are ``[start, end)``, clamped)."""
        s = np.asarray(s_m, dtype=np.float64)
        if s.ndim == 1 and s.size > 1000 and np.all(np.diff(s) >= 0):
            k = sorted_searchsorted(self.boundaries_m, s, side="right") - 1
        else:
            k = np.searchsorted(self.boundaries_m, s, side="right") - 1
        return np.clip(k, 0, self.class_index.size - 1)

    def class_at(self, s_m: np.ndarray) -> np.ndarray:
        """Class index 0..7 at each distance in m."""
        return self.class_index[self.segment_at(s_m)]


def _hann_step(x: np.ndarray) -> np.ndarray:
    """0 for x <= -1/2, 1 for x >= 1/2, the integral of a Hann window in between."""
    x = np.clip(x, -0.5, 0.5)
    return x + 0.5 + np.sin(2.0 * np.pi * x) / (2.0 * np.pi)


def log_amplitude(layout: ClassLayout, s_m: np.ndarray, blend_m: float = DEFAULT_BLEND_M
                  ) -> np.ndarray:
    """``a(s) = ln sqrt(G_d(n0) / 1 m^3)`` along the road, blended at class changes.

    See the module docstring; ``blend_m = 0`` gives the plain steps.
    """
    if not (math.isfinite(blend_m) and blend_m >= 0):
        raise ConfigError(f"blend_m must be a non-negative length in m, got {blend_m!r}")
    s = np.asarray(s_m, dtype=np.float64)
    level = 0.5 * np.log(np.array([gd_n0_m3(int(k)) for k in range(len(CLASSES))]))
    a_seg = level[layout.class_index]
    if blend_m == 0 or a_seg.size == 1:
        return a_seg[layout.segment_at(s)]
    b = layout.boundaries_m[1:-1]
    jump = np.diff(a_seg)
    half = 0.5 * blend_m
    if s.ndim == 1 and np.all(np.diff(s) >= 0):
        lo = sorted_searchsorted(b, s - half, side="right")  # changes wholly behind s
        hi = sorted_searchsorted(b, s + half, side="left")  # changes begun before s + half
    else:
        lo = np.searchsorted(b, s - half, side="right")
        hi = np.searchsorted(b, s + half, side="left")
    out = a_seg[lo].copy()
    for k in range(int(np.max(hi - lo, initial=0))):
        j = lo + k
        active = j < hi
        jj = j[active]
        out[active] += jump[jj] * _hann_step((s[active] - b[jj]) / blend_m)
    return out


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
        _amplitude_factor(self.amplitude)
        _check_band(self.n_min_cpm, self.n_max_cpm)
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
