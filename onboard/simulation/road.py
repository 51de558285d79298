"""The one ISO 8608 road-profile generator (thesis Section 4.2.3).

Every synthetic road of the project comes from here: the tracks that
:mod:`replay.road` streams into OpenCRG files (``RoadSettings``,
``RoadGenerator`` build on these functions) and the roads that the ride
simulator (:mod:`onboard.simulation.ride`) rides. Pure functions of numpy
arrays; elevations in m, distances in m, spatial frequencies in cycles/m,
one-sided PSDs in m^3.

Sine superposition (thesis Eq. 4.4-4.8)
---------------------------------------
``z(s) = sum_i A_i sin(2 pi n_i s + phi_i)`` with ``I`` lines
``n_i = n_1 + (i - 1) dn`` equally spaced over ``[n_1, n_I]`` (default 1,000
lines over 0.011-2.83 cycles/m, as in the thesis) and phases uniform in
``[0, 2 pi)`` drawn from a seeded generator. The amplitude is
``A_i = sqrt(2 G_d(n_i) dn)`` (``amplitude="one-sided"``), which makes ``G_d`` the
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
  Two options keep the realisations of both of its callers: ``fft_length``
  (``"fast"``: the smallest even length with small prime factors, replay's
  tracks; ``"even"``: the smallest even length, the simulator's roads) and
  ``wave`` (``"sin"`` or ``"cos"``: which of the two the phases belong to).
  Both draw the phases alike, one per FFT bin from ``default_rng(seed)``,
  so for one FFT length and seed the lines are the same.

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
the road is exactly the stationary road of its class. The simulator's roads
(:func:`piecewise_road`) move ``a`` along a raised cosine instead
(``transition="cosine"``, ``H(x) = (1 - cos(pi (x + 1/2))) / 2``), over 2 m.

Roads on a fine grid for the simulator
--------------------------------------
:class:`Road` is a profile with its class per point; :func:`stationary_road`
and :func:`piecewise_road` make one on a 0.01 m grid with the band
0.005-10 cycles/m, which covers all ten octave bands of the classifier, by
:func:`fft_road_m` (a kilometre costs milliseconds).

Imports numpy, scipy, :mod:`onboard.iso8608` and :mod:`onboard.errors`.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
from scipy.fft import next_fast_len
from scipy.signal import CZT

from onboard.errors import ConfigError
from onboard.iso8608 import CLASSES, class_index, gd_m3, gd_n0_m3

__all__ = [
    "AMPLITUDES",
    "DEFAULT_BAND_CPM",
    "DEFAULT_BLEND_M",
    "DEFAULT_SINES",
    "FFT_LENGTHS",
    "TRANSITIONS",
    "WAVES",
    "ClassLayout",
    "Road",
    "SineSpectrum",
    "amplitude_factor",
    "check_band",
    "fft_road_m",
    "fft_spectrum",
    "iso_sines",
    "log_amplitude",
    "piecewise_road",
    "sine_sum_grid_m",
    "sine_sum_m",
    "sorted_searchsorted",
    "stationary_road",
]

#: Thesis Eq. 4.3/4.7: the band of the synthetic roads, cycles/m.
DEFAULT_BAND_CPM: tuple[float, float] = (0.011, 2.83)
#: Thesis Eq. 4.7: number of superposed sines.
DEFAULT_SINES = 1000
#: Length in m over which the amplitude moves from one class to the next.
DEFAULT_BLEND_M = 5.0
#: ``"one-sided"``: ``A = sqrt(2 G_d dn)`` (correct, default); ``"thesis"``: Eq. 4.5.
AMPLITUDES: tuple[str, ...] = ("one-sided", "thesis")
#: FFT lengths of :func:`fft_road_m`: ``"fast"`` (small prime factors) or ``"even"``.
FFT_LENGTHS: tuple[str, ...] = ("fast", "even")
#: ``"sin"`` or ``"cos"``: the wave the phases of :func:`fft_road_m` belong to.
WAVES: tuple[str, ...] = ("sin", "cos")
#: How the log amplitude moves at a class change: ``"hann"`` (the integral of
#: a Hann window, replay's tracks) or ``"cosine"`` (a raised cosine, the simulator's).
TRANSITIONS: tuple[str, ...] = ("hann", "cosine")

_BLOCK = 1 << 15  # samples per chirp-z block: fastest on a laptop, and 256 kB per array
_DIRECT_BLOCK = 4096  # points per block of the plain sum (memory: block x lines)


def amplitude_factor(amplitude: str) -> float:
    """``k`` of ``A_i = sqrt(k G_d dn)``: 2 for ``"one-sided"``, 1 for ``"thesis"`` (Eq. 4.5)."""
    if amplitude not in AMPLITUDES:
        raise ConfigError(f"amplitude must be one of {', '.join(AMPLITUDES)}, got {amplitude!r}")
    return 2.0 if amplitude == "one-sided" else 1.0


def check_band(n_min_cpm: float, n_max_cpm: float) -> None:
    """Raise :class:`ConfigError` unless ``0 < n_min_cpm < n_max_cpm`` (cycles/m, finite)."""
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
    factor = amplitude_factor(amplitude)
    check_band(n_min_cpm, n_max_cpm)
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


def _fft_length(n_points: int, fft_length: str = "fast") -> int:
    """An even FFT length >= n_points: with small prime factors (``"fast"``) or the smallest."""
    if fft_length not in FFT_LENGTHS:
        raise ConfigError(f"fft_length must be one of {', '.join(FFT_LENGTHS)}, "
                          f"got {fft_length!r}")
    if fft_length == "even":
        return max(2, int(2 * ((int(n_points) + 1) // 2)))
    n = max(2, int(n_points))
    while True:
        n = next_fast_len(n, real=True)
        if n % 2 == 0:
            return n
        n += 1


def fft_spectrum(n_points: int, ds_m: float, gd_n0_m3: float = 1.0, *,
                 n_min_cpm: float = DEFAULT_BAND_CPM[0], n_max_cpm: float = DEFAULT_BAND_CPM[1],
                 seed: int = 0, amplitude: str = "one-sided",
                 fft_length: str = "fast") -> SineSpectrum:
    """The lines :func:`fft_road_m` sums: ``n_i = i / L`` inside the band, ``L = N ds``.

    ``N`` is the smallest even length >= ``n_points`` with small prime
    factors (``fft_length="fast"``, so the FFT is fast) or the smallest even
    length (``"even"``); lines at 0 and at the Nyquist frequency are left out.
    ``A_i = sqrt(k G_d(n_i) / L)`` (k as in :func:`iso_sines`), phases from
    ``default_rng(seed)`` (one per FFT bin, so a seed gives the same phases for
    every band and amplitude).
    """
    factor = amplitude_factor(amplitude)
    check_band(n_min_cpm, n_max_cpm)
    if not (math.isfinite(ds_m) and ds_m > 0):
        raise ConfigError(f"ds_m must be a positive number of metres, got {ds_m!r}")
    n_fft = _fft_length(n_points, fft_length)
    length = n_fft * ds_m
    m = np.arange(n_fft // 2 + 1)
    n = m / length
    phase = np.random.default_rng(seed).uniform(0.0, 2.0 * np.pi, m.size)
    inside = (n >= n_min_cpm) & (n <= n_max_cpm) & (m > 0) & (m < n_fft // 2)
    amp = np.sqrt(factor * gd_m3(n[inside], gd_n0_m3) / length)
    return SineSpectrum(n[inside], amp, phase[inside])


def fft_road_m(n_points: int, ds_m: float, gd_n0_m3: float = 1.0, *,
               n_min_cpm: float = DEFAULT_BAND_CPM[0], n_max_cpm: float = DEFAULT_BAND_CPM[1],
               seed: int = 0, amplitude: str = "one-sided", fft_length: str = "fast",
               wave: str = "sin") -> np.ndarray:
    """A stationary ISO 8608 road of ``n_points`` samples ``ds_m`` apart, in m.

    The sum over the lines of :func:`fft_spectrum` (same PSD as
    :func:`iso_sines`' lines) evaluated at ``s = k ds`` by one inverse real
    FFT: ``sum A_i sin(2 pi n_i s + phi_i)``, or with ``wave="cos"`` the
    cosines of the same phases (the same PSD; the simulator's roads).
    """
    if wave not in WAVES:
        raise ConfigError(f"wave must be one of {', '.join(WAVES)}, got {wave!r}")
    spec = fft_spectrum(n_points, ds_m, gd_n0_m3, n_min_cpm=n_min_cpm, n_max_cpm=n_max_cpm,
                        seed=seed, amplitude=amplitude, fft_length=fft_length)
    n_fft = _fft_length(n_points, fft_length)
    bins = np.rint(spec.n_cpm * n_fft * ds_m).astype(np.int64)
    x = np.zeros(n_fft // 2 + 1, dtype=np.complex128)
    # sin(t + phi) = Re(exp(j (t + phi - pi/2))); irfft(X)[k] = (2/N) Re sum X_m e^{j 2 pi m k/N}.
    phase = spec.phase_rad - 0.5 * np.pi if wave == "sin" else spec.phase_rad
    x[bins] = 0.5 * n_fft * spec.amplitude_m * np.exp(1j * phase)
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


def _cosine_step(d_m: np.ndarray, blend_m: float) -> np.ndarray:
    """The raised cosine from 0 to 1 at distances ``d_m`` from a change inside ``blend_m``."""
    return 0.5 - 0.5 * np.cos(np.pi * (d_m + blend_m / 2) / blend_m)


def log_amplitude(layout: ClassLayout, s_m: np.ndarray, blend_m: float = DEFAULT_BLEND_M,
                  transition: str = "hann") -> np.ndarray:
    """``a(s) = ln sqrt(G_d(n0) / 1 m^3)`` along the road, blended at class changes.

    See the module docstring; ``blend_m = 0`` gives the plain steps;
    ``transition`` is one of :data:`TRANSITIONS`.
    """
    if not (math.isfinite(blend_m) and blend_m >= 0):
        raise ConfigError(f"blend_m must be a non-negative length in m, got {blend_m!r}")
    if transition not in TRANSITIONS:
        raise ConfigError(f"transition must be one of {', '.join(TRANSITIONS)}, "
                          f"got {transition!r}")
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
        d = s[active] - b[jj]
        step = _hann_step(d / blend_m) if transition == "hann" else _cosine_step(d, blend_m)
        out[active] += jump[jj] * step
    return out




@dataclass(frozen=True)
class Road:
    """An elevation profile on a uniform grid with its class per point.

    ``z_m[i]`` is the elevation at ``s = i * ds_m``; ``class_index[i]`` the
    ISO 8608 class (0..7) that the road was made with there.
    """

    ds_m: float
    z_m: np.ndarray
    class_index: np.ndarray

    @property
    def length_m(self) -> float:
        """Length in m."""
        return (self.z_m.size - 1) * self.ds_m

    def elevation_m(self, s_m: np.ndarray) -> np.ndarray:
        """Elevation at distances ``s_m`` (linear interpolation, clamped at the ends)."""
        return np.interp(np.asarray(s_m, dtype=np.float64) / self.ds_m,
                         np.arange(self.z_m.size, dtype=np.float64), self.z_m)

    def class_at(self, s_m: np.ndarray) -> np.ndarray:
        """Class index at distances ``s_m`` (nearest grid point, clamped)."""
        i = np.clip(np.rint(np.asarray(s_m) / self.ds_m).astype(np.int64), 0,
                    self.z_m.size - 1)
        return self.class_index[i]


def stationary_road(cls: str | int, length_m: float, ds_m: float = 0.01, seed: int = 0,
                    n_min_cpm: float = 0.005, n_max_cpm: float = 10.0,
                    amplitude: str = "one-sided") -> Road:
    """A road of one ISO 8608 class (``G_d(n0)`` at the class centre)."""
    return piecewise_road([(length_m, cls)], ds_m=ds_m, seed=seed, n_min_cpm=n_min_cpm,
                          n_max_cpm=n_max_cpm, amplitude=amplitude)


def piecewise_road(segments: Sequence[tuple[float, str | int]], ds_m: float = 0.01,
                   seed: int = 0, n_min_cpm: float = 0.005, n_max_cpm: float = 10.0,
                   amplitude: str = "one-sided", blend_m: float = 2.0) -> Road:
    """A road of consecutive ``(length_m, class)`` segments joined without steps.

    One unit road of :func:`fft_road_m` (``fft_length="even"``,
    ``wave="cos"``) scaled by :func:`log_amplitude` with the raised cosine
    over ``blend_m`` centred on each change; the class of the grid points in
    a blend zone is the class of the segment the point belongs to.
    """
    if not segments:
        raise ConfigError("a road needs at least one segment")
    lengths = np.array([float(s[0]) for s in segments])
    if np.any(~np.isfinite(lengths)) or np.any(lengths <= 0):
        raise ConfigError("segment lengths must be positive")
    idx = np.array([class_index(c) if isinstance(c, str) else int(c) for c, in
                    ((s[1],) for s in segments)])
    if np.any((idx < 0) | (idx >= len(CLASSES))):
        raise ConfigError("segment classes must be A..H")
    n_points = int(np.ceil(lengths.sum() / ds_m)) + 1
    z = fft_road_m(n_points, ds_m, 1.0, n_min_cpm=n_min_cpm, n_max_cpm=n_max_cpm, seed=seed,
                   amplitude=amplitude, fft_length="even", wave="cos")
    s = np.arange(n_points) * ds_m
    layout = ClassLayout(np.concatenate([[0.0], np.cumsum(lengths)]), idx)
    la = log_amplitude(layout, s, blend_m, transition="cosine")
    return Road(ds_m=ds_m, z_m=z * np.exp(la), class_index=layout.class_at(s).astype(np.int8))
