"""Onboard ISO 8608 roughness classifier from suspension travel (thesis Appendix B).

One class per second of riding from front and rear suspension travel and the
speed, all sampled uniformly at ``fs_hz`` (an integer number of samples per
second). The thesis gives the chain (travel PSD, division by ``|H|^2``,
temporal to spatial frequency, Gaussian octave-band smoothing, mean of front
and rear, minimum-distance classifier, Eq. B.17-B.19 and 3.15) and leaves open
what decides accuracy. These are the choices made here:

Analysis window
    Second ``k`` (samples ``[k fs, (k+1) fs)``) is classified from a window of
    ``window_s`` (default 4 s) centred on it, one window per second. A
    centred window keeps the class of a second within ``window_s / 2`` of a
    class change (2 s at the default) clean; a longer window resolves lower
    spatial frequencies and averages more, a shorter one follows the road
    faster. Each window is linearly detrended (static sag and slow pitch under
    braking are not roughness) and Hann-weighted; its periodogram is the
    one-sided travel PSD in m^2/Hz.
Front and rear
    The two road estimates ``P_f / |H_f|^2`` and ``P_r / |H_r|^2`` are
    averaged with weights ``|H|^2`` per spectral line, i.e.
    ``(P_f + P_r) / (|H_f|^2 + |H_r|^2)``: the mean of the thesis, weighted so
    that a line where one transfer function has a wheelbase notch
    (``n = (2k+1)/(2p)`` for heave) is carried by the other sensor instead
    of being divided by nearly zero. Spatial PSD ``G(n) = v S(f)`` at
    ``n = f / v`` with ``v`` the window's mean speed (Eq. B.18/B.19).
Band masking
    A band votes only if the window resolves all of it: its lower edge lies at
    or above the third spectral line (the first two carry the detrend and
    window leakage), its upper edge at or below ``max_fraction_nyquist`` of the
    Nyquist frequency, it holds at least ``min_lines_per_band`` lines, the
    sensors see it above their noise floor (mean travel PSD in the band at
    least ``snr_min`` times the quantisation/noise PSD ``2 sigma^2 / fs``),
    and the road reaches the sensors there (band mean of ``(|H_f|^2 +
    |H_r|^2)/2`` at least ``min_gain**2``). Far above wheel hop the tyre
    filters the road and ``|H|`` is weak: such bands drop out by the last two
    rules. The distance of Eq. 3.15 is averaged over the bands that vote.
Dampers
    Without damper tables the transfer functions use the vehicle's linear
    ``*_damping_nspm`` and are computed once. With ``[damper.front]`` /
    ``[damper.rear]`` tables each window gets its own equivalent linear
    damping (:meth:`onboard.dampers.DamperCurve.equivalent_damping_nspm`,
    the statistical linearisation ``E[F(v) v] / E[v^2]`` for Gaussian
    travel velocity) at its measured velocity level: the rms wheel-travel
    velocity from the window's travel spectrum, ``s^2 = sum (2 pi f)^2 (P(f)
    - N) df / r^2`` over all lines (``N`` the sensor-noise PSD, ``r`` the
    travel ratio), so neither the sampling rate (a central difference at
    50 Hz sees 61 % of a 13 Hz velocity) nor the sensor resolution biases
    it. A digressive damper damps less on rough roads, where the travel is
    fast: the linear classifier then takes the larger travel for a rougher
    road. The response for each window's damping is exact
    (:func:`onboard.transfer.damping_response`).
Certainty
    Each classified second carries its ``G_d(n0)`` estimate (the geometric
    mean of its voting bands moved to ``n0`` along the ``w = 2`` line) and its
    margin in decades: the smallest shift of all its band values together
    (in log10) that would change the class Eq. 3.15 picks, towards the
    nearer neighbour. When every band says the same, that is the distance of
    ``log10 G_d(n0)`` to the nearer class limit (at most ``log10 2 = 0.301``,
    at the class centre); bands that disagree make it smaller.
Null seconds
    A second gets ``class = None`` and a reason, never a guess:
    ``standstill`` (its mean speed below ``min_speed_mps``), ``gap`` (a NaN
    or missing sample in the window), ``edge`` (the window reaches past the
    start or end of the data), ``acceleration`` (speed in the window spans
    more than ``max_speed_span`` times its mean: the frequency mapping is
    not valid), ``too_few_bands`` (fewer than ``min_bands`` bands vote).
    Speed alone does not bias the estimate: for a w = 2 road the travel PSD
    at a fixed temporal frequency is proportional to speed, so a window's
    mean speed is the right one for gentle acceleration.

Streaming: :class:`RoughnessClassifier` takes samples in chunks of any size
and gives the same seconds as one call on the whole signal (windows are
processed in the order they complete, each from the same samples).

Imports numpy and :mod:`onboard` modules below it.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, fields
from typing import Any

import numpy as np

from onboard.errors import ConfigError, SignalError
from onboard.iso8608 import (
    BAND_CENTRES_CPM,
    BAND_EDGES_CPM,
    SMOOTHING_SIGMA_OCT,
    classify_bands,
    octave_band_matrix_m3,
)
from onboard.limits import MAX_WINDOW_S
from onboard.transfer import damping_response, delay_free_response
from onboard.vehicle import Vehicle

__all__ = [
    "MAX_WINDOW_S",
    "REASONS",
    "RoughnessClassifier",
    "RoughnessConfig",
    "SecondResults",
    "class_margin_dec",
    "classify_roughness",
]

#: Reasons a second can be unclassified, in order of precedence.
REASONS = ("standstill", "gap", "edge", "acceleration", "too_few_bands")

_BLOCK_WINDOWS = 1024  # windows per vectorised block: bounds memory, not results
_BLOCK_SAMPLES = 1 << 21  # ... and at most about this many window samples per block


@dataclass(frozen=True)
class RoughnessConfig:
    """Settings of the roughness classifier (see the module docstring).

    Attributes
    ----------
    window_s:
        Analysis window in s, centred on each second (1 .. :data:`MAX_WINDOW_S`).
    min_speed_mps:
        Below this mean speed a second is standstill (docs/architecture.md §3.4: 2.5 m/s).
    max_speed_span:
        Largest ``(v_max - v_min) / v_mean`` within a window.
    min_lines_per_band:
        Fewest spectral lines inside a band for it to vote.
    max_fraction_nyquist:
        Highest usable frequency as a fraction of ``fs / 2``.
    min_bands:
        Fewest voting bands for a class.
    snr_min:
        Band travel PSD over sensor-noise PSD needed to vote.
    sensor_noise_m:
        rms noise of each travel signal in m; the default is the quantisation
        noise of a 0.1 mm resolution (``0.1 mm / sqrt(12)``).
    min_gain:
        Least rms ``|H|`` in a band for it to vote.
    """

    window_s: float = 4.0
    min_speed_mps: float = 2.5
    max_speed_span: float = 1.0
    min_lines_per_band: int = 3
    max_fraction_nyquist: float = 0.8
    min_bands: int = 2
    snr_min: float = 10.0
    sensor_noise_m: float = 1e-4 / np.sqrt(12.0)
    min_gain: float = 0.05

    def __post_init__(self) -> None:
        checks = [
            (1.0 <= self.window_s <= MAX_WINDOW_S,
             f"window_s must be 1..{MAX_WINDOW_S:g} s, got {self.window_s!r}"),
            (self.min_speed_mps > 0, "min_speed_mps must be > 0"),
            (self.max_speed_span > 0, "max_speed_span must be > 0"),
            (self.min_lines_per_band >= 1, "min_lines_per_band must be >= 1"),
            (0 < self.max_fraction_nyquist <= 1, "max_fraction_nyquist must be in (0, 1]"),
            (1 <= self.min_bands <= len(BAND_CENTRES_CPM), "min_bands must be 1..10"),
            (self.snr_min >= 0, "snr_min must be >= 0"),
            (self.sensor_noise_m >= 0, "sensor_noise_m must be >= 0"),
            (self.min_gain >= 0, "min_gain must be >= 0"),
        ]
        for ok, message in checks:
            if not ok:
                raise ConfigError(f"roughness classifier: {message}")

    def to_dict(self) -> dict[str, float | int]:
        """Plain dict, for the classified log's ``classifier`` entry."""
        return {k: float(v) if isinstance(v, float | np.floating) else v
                for k, v in asdict(self).items()}


@dataclass(frozen=True)
class SecondResults:
    """Per-second output of the classifier (arrays of equal length).

    Attributes
    ----------
    second:
        Index ``k`` of the second from the start of the stream.
    speed_mps:
        Mean speed in that second (NaN if it had no valid speed sample).
    distance_m:
        Distance travelled in that second in m (``speed_mps * 1 s``; 0 where NaN).
    class_index:
        0..7 for A..H, -1 for unclassified.
    reason:
        ``None`` where classified, else one of :data:`REASONS`.
    gd_n0_m3:
        Estimated ``G_d(n0)`` in m^3 (NaN where unclassified).
    bands_used:
        Number of octave bands that voted.
    damping_nspm:
        Front and rear suspension damping (N s/m) the window's transfer
        functions used, shape (k, 2): the vehicle's ``*_damping_nspm``, or the
        equivalent damping of its damper tables at the window's travel
        velocity (NaN where the window was not analysed).
    margin_dec:
        Distance in decades to the nearer class boundary (module docstring,
        "Certainty"); NaN where unclassified.
    """

    second: np.ndarray
    speed_mps: np.ndarray
    distance_m: np.ndarray
    class_index: np.ndarray
    reason: tuple[str | None, ...]
    gd_n0_m3: np.ndarray
    bands_used: np.ndarray
    damping_nspm: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    margin_dec: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def __post_init__(self) -> None:
        if self.damping_nspm.shape != (self.second.size, 2):
            object.__setattr__(self, "damping_nspm", np.full((self.second.size, 2), np.nan))
        if self.margin_dec.shape != (self.second.size,):
            object.__setattr__(self, "margin_dec", np.full(self.second.size, np.nan))

    def __len__(self) -> int:
        return int(self.second.size)

    @staticmethod
    def empty() -> SecondResults:
        """No seconds."""
        return SecondResults(np.zeros(0, np.int64), np.zeros(0), np.zeros(0),
                             np.zeros(0, np.int8), (), np.zeros(0), np.zeros(0, np.int8))

    def take(self, index: np.ndarray | slice) -> SecondResults:
        """The seconds at ``index`` (an index array or a slice)."""
        idx = np.arange(len(self))[index]
        arrays: dict[str, Any] = {f.name: getattr(self, f.name)[idx] for f in fields(self)
                                  if f.name != "reason"}
        return SecondResults(reason=tuple(self.reason[i] for i in idx), **arrays)

    @staticmethod
    def concat(parts: list[SecondResults]) -> SecondResults:
        """Join results in order."""
        parts = [p for p in parts if len(p)]
        if not parts:
            return SecondResults.empty()
        arrays: dict[str, Any] = {f.name: np.concatenate([getattr(p, f.name) for p in parts])
                                  for f in fields(SecondResults) if f.name != "reason"}
        return SecondResults(reason=tuple(r for p in parts for r in p.reason), **arrays)


class RoughnessClassifier:
    """Streaming classifier: push samples, get the seconds that are complete.

    Parameters
    ----------
    vehicle:
        The half-vehicle model whose transfer functions invert the travel.
    fs_hz:
        Sample rate in Hz; ``fs_hz`` must be a whole number of samples per second.
    config:
        Classifier settings.

    Second ``k`` is released once the samples up to the end of its window
    have arrived (``window_s / 2 + 0.5`` s of latency); :meth:`finish`
    releases the rest with reason ``edge`` where their window is incomplete.
    """

    def __init__(self, vehicle: Vehicle, fs_hz: float,
                 config: RoughnessConfig | None = None) -> None:
        self.config = cfg = config or RoughnessConfig()
        if not np.isfinite(fs_hz) or fs_hz <= 0 or abs(fs_hz - round(fs_hz)) > 1e-9:
            raise ConfigError(f"fs_hz must be a whole number of samples per second, got {fs_hz}")
        self.fs_hz = float(fs_hz)
        self._per = round(fs_hz)
        self._w = round(cfg.window_s * self._per)
        if self._w < 16:
            raise ConfigError("window_s * fs_hz gives fewer than 16 samples per window")
        # Window of second k starts at sample k * per + offset.
        self._offset = (self._per - self._w) // 2
        f = np.fft.rfftfreq(self._w, d=1.0 / self.fs_hz)
        self._f = f
        self._p = vehicle.wheelbase_m
        taper = np.hanning(self._w + 2)[1:-1]  # no zero end points: all samples count
        self._taper = taper
        self._psd_scale = 2.0 / (self.fs_hz * np.sum(taper**2))
        tt = np.arange(self._w) - (self._w - 1) / 2.0
        self._tt = tt / np.sqrt(np.sum(tt**2))
        self._noise_psd = 2.0 * cfg.sensor_noise_m**2 / self.fs_hz
        self._f_lo = f[2]
        self._f_hi = cfg.max_fraction_nyquist * self.fs_hz / 2.0
        # Only lines from the third up to f_hi ever vote; the rest are not computed.
        self._lines = np.flatnonzero((f >= self._f_lo) & (f <= self._f_hi))
        if self._lines.size < cfg.min_lines_per_band:
            raise ConfigError("window_s too short for this sample rate: no usable spectral lines")
        self._log2_f = np.log2(f[self._lines])
        self._g = delay_free_response(vehicle, f[self._lines])
        # Damper tables: a damping per window (module docstring, "Dampers").
        self._vehicle = vehicle
        self._damped = (damping_response(vehicle, f[self._lines])
                        if vehicle.has_damper_tables else None)
        w2_df = (2.0 * np.pi * f) ** 2 * (f[1] - f[0])
        self._w2_df = w2_df
        self._noise_velocity_ms = self._noise_psd * float(w2_df.sum())
        self._buf = np.zeros((3, 0))
        self._buf_start = 0  # sample index of _buf[:, 0]
        self._n_in = 0  # samples received
        self._next = 0  # next second to release
        self._finished = False

    # -- streaming -------------------------------------------------------------
    def push(self, speed_mps: np.ndarray, susp_front_m: np.ndarray,
             susp_rear_m: np.ndarray) -> SecondResults:
        """Add samples (equal-length 1-D arrays; NaN marks missing data)."""
        if self._finished:
            raise ConfigError("push() after finish(): start a new classifier")
        chunk = np.vstack([np.asarray(a, dtype=np.float64).ravel()
                           for a in (speed_mps, susp_front_m, susp_rear_m)]) if (
            np.size(speed_mps) == np.size(susp_front_m) == np.size(susp_rear_m)) else None
        if chunk is None:
            raise SignalError("speed, front and rear travel chunks differ in length")
        self._buf = chunk if self._buf.shape[1] == 0 else np.concatenate([self._buf, chunk], axis=1)
        self._n_in += chunk.shape[1]
        # Second k is ready when its window end k*per + offset + w <= n_in.
        ready_until = (self._n_in - self._offset - self._w) // self._per + 1
        ready_until = min(ready_until, self._n_in // self._per)
        out = self._release(self._next, max(ready_until, self._next))
        return out

    def finish(self) -> SecondResults:
        """Release the remaining whole seconds (incomplete windows get ``edge``)."""
        if self._finished:
            return SecondResults.empty()
        self._finished = True
        return self._release(self._next, self._n_in // self._per)

    # -- internals ---------------------------------------------------------------
    def _release(self, k0: int, k1: int) -> SecondResults:
        if k1 <= k0:
            return SecondResults.empty()
        # A block's windows span block * per + w samples; keep that bounded at
        # any rate (at the default 200 Hz and 4 s it is the full 1024 windows).
        block = max(1, min(_BLOCK_WINDOWS, _BLOCK_SAMPLES // (self._w + self._per)))
        parts = [self._classify_seconds(k, min(k + block, k1))
                 for k in range(k0, k1, block)]
        self._next = k1
        # Keep what the next second's window and the second itself still need.
        keep_from = min(self._next * self._per + self._offset, self._next * self._per)
        drop = max(0, min(keep_from - self._buf_start, self._buf.shape[1]))
        if drop:
            self._buf = self._buf[:, drop:]
            self._buf_start += drop
        return SecondResults.concat(parts)

    def _take(self, start: int, length: int) -> np.ndarray:
        """Samples [start, start+length) as (3, length); NaN outside what was received."""
        out = np.full((3, length), np.nan)
        lo, hi = max(start, self._buf_start), min(start + length,
                                                   self._buf_start + self._buf.shape[1])
        if hi > lo:
            out[:, lo - start:hi - start] = self._buf[:, lo - self._buf_start:hi - self._buf_start]
        return out

    def _classify_seconds(self, k0: int, k1: int) -> SecondResults:
        cfg, per, w = self.config, self._per, self._w
        ks = np.arange(k0, k1)
        n = ks.size
        # The seconds themselves: mean speed and distance.
        own = self._take(k0 * per, n * per)[0].reshape(n, per)
        valid_v = np.isfinite(own)
        counts = valid_v.sum(axis=1)
        speed = np.where(counts > 0, np.where(valid_v, own, 0.0).sum(axis=1) /
                         np.maximum(counts, 1), np.nan)
        distance = np.where(np.isfinite(speed), speed, 0.0) * 1.0
        # Their windows, as strided views (no copies).
        starts = ks * per + self._offset
        span = self._take(int(starts[0]), int(starts[-1] - starts[0]) + w)
        win = np.lib.stride_tricks.sliding_window_view(span, w, axis=1)[:, ::per]  # (3, n, w)
        edge = (starts < 0) | (starts + w > self._n_in)
        finite = np.isfinite(win).all(axis=(0, 2))
        with np.errstate(invalid="ignore", divide="ignore"):
            v_mean = win[0].mean(axis=1)
            span_rel = (win[0].max(axis=1) - win[0].min(axis=1)) / v_mean
        moving = speed >= cfg.min_speed_mps
        steady = (span_rel <= cfg.max_speed_span) & (v_mean >= cfg.min_speed_mps)
        code = np.select(
            [~np.isfinite(speed), ~moving, edge, ~finite, ~steady],
            [1, 0, 2, 1, 3], default=-1)
        ok = code < 0
        cls = np.full(n, -1, dtype=np.int8)
        gd0 = np.full(n, np.nan)
        used = np.zeros(n, dtype=np.int8)
        damping = np.full((n, 2), np.nan)
        margin = np.full(n, np.nan)
        if ok.any():
            cls[ok], gd0[ok], used[ok], damping[ok], margin[ok] = self._classify_windows(
                win[1][ok], win[2][ok], v_mean[ok])
            code[ok & (cls < 0)] = 4
        reasons = tuple(None if c < 0 else REASONS[c] for c in code.tolist())
        return SecondResults(second=ks.astype(np.int64), speed_mps=speed, distance_m=distance,
                             class_index=cls, reason=reasons, gd_n0_m3=gd0,
                             bands_used=used, damping_nspm=damping, margin_dec=margin)

    def _classify_windows(self, front: np.ndarray, rear: np.ndarray, v_mean: np.ndarray
                          ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray,
                                     np.ndarray]:
        """Classify windows (k, w) of front and rear travel at mean speeds (k,)."""
        cfg = self.config
        x = np.stack([front, rear])  # (2, k, w)
        x -= x.mean(axis=2, keepdims=True)
        x -= (x @ self._tt)[..., None] * self._tt
        x *= self._taper
        full = np.fft.rfft(x, axis=2)
        spec = full[..., self._lines]
        psd = spec.real**2
        psd += spec.imag**2
        psd *= self._psd_scale  # (2, k, m) one-sided m^2/Hz
        travel = psd[0] + psd[1]
        if self._damped is None:
            gain = self._g.gain_sum(v_mean)  # (k, m)
            cf = np.full(v_mean.size, self._vehicle.front_damping_nspm)
            cr = np.full(v_mean.size, self._vehicle.rear_damping_nspm)
        else:
            cf, cr = self._window_damping(full)
            gain = self._damped.at_damping(cf, cr).gain_sum(v_mean)
        with np.errstate(divide="ignore", invalid="ignore"):
            g_road = v_mean[:, None] * travel / gain  # m^3 at n = f / v
        y = self._log2_f[None, :] - np.log2(v_mean)[:, None]  # log2 of n in cycles/m
        smoothed, band_travel, band_gain, lines = _band_sums(y, g_road, travel, gain)
        lo_t = BAND_EDGES_CPM[None, :, 0] * v_mean[:, None]
        hi_t = BAND_EDGES_CPM[None, :, 1] * v_mean[:, None]
        mask = ((lo_t >= self._f_lo) & (hi_t <= self._f_hi)
                & (lines >= cfg.min_lines_per_band)
                & (band_travel >= cfg.snr_min * self._noise_psd)
                & (band_gain >= cfg.min_gain**2))
        result = classify_bands(smoothed, mask)
        cls = np.where(result.bands_used >= cfg.min_bands, result.class_index, -1)
        gd0 = np.where(cls >= 0, result.gd_n0_m3, np.nan)
        margin = np.where(cls >= 0, class_margin_dec(smoothed, mask, result.class_index), np.nan)
        return (cls.astype(np.int8), gd0, result.bands_used.astype(np.int8),
                np.column_stack([cf, cr]), margin)


    def _window_damping(self, spectrum: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Equivalent front and rear damping (N s/m) of windows with travel spectra (2, k, l)."""
        power = spectrum.real**2 + spectrum.imag**2
        mean_square = (power @ self._w2_df) * self._psd_scale - self._noise_velocity_ms
        v = self._vehicle
        out = []
        for i, (table, ratio, linear) in enumerate((
                (v.damper_front, v.front_travel_ratio, v.front_damping_nspm),
                (v.damper_rear, v.rear_travel_ratio, v.rear_damping_nspm))):
            if table is None:
                out.append(np.full(power.shape[1], linear))
            else:
                rms = np.sqrt(np.maximum(mean_square[i], 0.0)) / ratio
                out.append(np.asarray(table.equivalent_damping_nspm(rms)))
        return out[0], out[1]


def class_margin_dec(smoothed_m3: np.ndarray, mask: np.ndarray,
                     class_index: np.ndarray) -> np.ndarray:
    """Smallest common shift (decades) of the band values that changes Eq. 3.15's class.

    ``smoothed_m3`` and ``mask`` (k, 10) as given to
    :func:`onboard.iso8608.classify_bands`, ``class_index`` (k,) its result.
    With ``x_b`` the bands' log10 distance above class A's line, class ``c``
    has distance ``F(c s) = mean_b |x_b - c s|`` (``s = log10 4``), convex in
    ``c s``, so a shift ``d`` of every ``x_b`` first hands the second to a
    neighbour, where ``F(c s - d) = F((c +- 1) s - d)``. That difference is
    piecewise linear in ``d`` with kinks where a band crosses a class
    line, so its root is found exactly. A tie goes to the higher class, as in
    ``classify_bands``. NaN where ``class_index < 0``; a side without a
    neighbour class (A below, H above) does not count.
    """
    s = np.atleast_2d(np.asarray(smoothed_m3, dtype=np.float64))
    m = np.atleast_2d(np.asarray(mask, dtype=bool))
    c = np.atleast_1d(np.asarray(class_index))
    with np.errstate(divide="ignore", invalid="ignore"):
        x = np.log10(s) - np.log10(octave_band_matrix_m3()[:, 0])[None, :]
    use = m & np.isfinite(x)
    step = float(np.log10(4.0))
    n_cls = octave_band_matrix_m3().shape[1]
    count = np.maximum(use.sum(axis=1), 1)
    xs = np.where(use, x, 0.0)
    out = np.full(c.shape, np.inf)

    def dist(centre: np.ndarray) -> np.ndarray:  # F at lines centre (k, j) -> (k, j)
        diff = np.abs(xs[:, None, :] - centre[..., None])
        return np.where(use[:, None, :], diff, 0.0).sum(axis=2) / count[:, None]

    for side in (1, -1):
        has = (c >= 0) & (c + side >= 0) & (c + side < n_cls)
        a, b = c * step, (c + side) * step
        # Candidate shifts: where a band crosses line a or b (kinks), and far out.
        kinks = side * np.concatenate([a[:, None] - x, b[:, None] - x], axis=1)
        kinks = np.where(np.concatenate([use, use], axis=1) & (kinks > 0), kinks, np.inf)
        kinks = np.sort(np.concatenate([np.zeros((c.size, 1)), kinks,
                                        np.full((c.size, 1), 4.0 * step)], axis=1), axis=1)
        kinks = np.where(np.isfinite(kinks), kinks, 4.0 * step)
        d = side * kinks  # shifts in the direction of the neighbour
        gap = dist(a[:, None] - d) - dist(b[:, None] - d)  # > 0: the neighbour is nearer
        # classify_bands breaks ties by 1e-12 towards the higher class: upwards a
        # tie already moves the second up, downwards it must be passed by that.
        cross = gap > -1e-12 if side == 1 else gap > 1e-12
        first = np.argmax(cross, axis=1)
        found = cross[np.arange(c.size), first] & has
        j = np.maximum(first, 1)
        g0, g1 = gap[np.arange(c.size), j - 1], gap[np.arange(c.size), j]
        k0, k1 = kinks[np.arange(c.size), j - 1], kinks[np.arange(c.size), j]
        with np.errstate(divide="ignore", invalid="ignore"):
            root = np.where(first == 0, 0.0,
                            np.maximum(k0 + (0.0 - g0) * (k1 - k0) / (g1 - g0), 0.0))
        out = np.where(found, np.minimum(out, root), out)
    return np.where(c >= 0, out, np.nan)


def _band_sums(y: np.ndarray, g_road: np.ndarray, travel: np.ndarray,
               gain: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Gaussian octave-band means of three spectra, two bands per line.

    ``y = log2(n)`` of each line, shape (k, m). Band centres are whole
    octaves (``log2 n_c = b - 7``) and a band reaches one octave either side
    (open), so a line lies in band ``floor(y) + 7`` at ``u = frac(y)`` and in
    the next band up at ``u = frac(y) - 1``: two weights per line instead of
    ten, accumulated with ``bincount``. Equal to
    :func:`onboard.iso8608.band_weights` (tested).
    Returns band means of ``g_road``, ``travel / 2``, ``gain / 2`` and the
    number of lines in each band, each (k, 10).
    """
    k, m = y.shape
    nb = len(BAND_CENTRES_CPM)
    base = np.floor(y)
    frac = y - base
    lower = base.astype(np.int64) + 7
    dump = k * nb  # one extra bin collects lines outside every band
    row_base = (np.arange(k, dtype=np.int64) * nb)[:, None]
    idx = np.empty((2, k, m), dtype=np.int64)
    wts = np.empty((2, k, m))
    for i, (band, u) in enumerate(((lower, frac), (lower + 1, frac - 1.0))):
        valid = (band >= 0) & (band < nb) & (np.abs(u) < 1.0)
        idx[i] = np.where(valid, row_base + band, dump)
        np.exp(-0.5 / SMOOTHING_SIGMA_OCT**2 * u * u, out=wts[i])
        wts[i][~valid] = 0.0
    idx_f, wts_f = idx.ravel(), wts.ravel()
    n_bins = dump + 1

    def acc(values: np.ndarray) -> np.ndarray:
        vals = np.broadcast_to(values, (2, k, m)).ravel()
        return np.bincount(idx_f, weights=wts_f * vals, minlength=n_bins)[:dump].reshape(k, nb)

    wsum = np.bincount(idx_f, weights=wts_f, minlength=n_bins)[:dump].reshape(k, nb)
    lines = np.bincount(idx_f, minlength=n_bins)[:dump].reshape(k, nb)
    with np.errstate(divide="ignore", invalid="ignore"):
        return (acc(g_road) / wsum, acc(travel) / (2.0 * wsum), acc(gain) / (2.0 * wsum),
                lines)


def classify_roughness(vehicle: Vehicle, fs_hz: float, speed_mps: np.ndarray,
                       susp_front_m: np.ndarray, susp_rear_m: np.ndarray,
                       config: RoughnessConfig | None = None) -> SecondResults:
    """Classify a whole signal at once (the same as streaming it in any chunks)."""
    clf = RoughnessClassifier(vehicle, fs_hz, config)
    return SecondResults.concat([clf.push(speed_mps, susp_front_m, susp_rear_m), clf.finish()])
