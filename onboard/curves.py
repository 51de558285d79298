"""Curve detection from banking angle and speed (thesis Section 4.2.3).

The thesis classifies curves onboard from the vehicle's speed and banking
(lean) angle: a curve is detected when the banking angle exceeds a threshold,
so that parking and overtaking are not counted, and for each curve its length,
mean and maximum curvature are stored. This module does that as a stream and
also gives, for every whole second, the mean curvature inside curves that the
lateral histogram (thesis Table 5.2) needs.

Curvature from banking (steady turning, Cossalter, *Motorcycle Dynamics*):
``c = g tan(phi_i) / v^2`` with ``g = 9.80665 m/s^2``. ``phi_i`` is the roll
angle of an ideal zero-width tyre. By default no tyre-width correction is
applied (``phi_i = phi``). With ``tyre_crown_radius_m = t > 0`` and
``cog_height_m = h`` the measured roll angle is taken to be
``phi = phi_i + arcsin(t sin(phi_i) / (h - t))`` and is solved for ``phi_i``.

Definition of a curve (the same in one piece and in chunks):

* A sample is *valid* if speed and lean are finite, the speed is at least
  ``min_speed_mps`` and ``|lean| < pi/2``. Invalid samples (NaN, standstill)
  are *gaps*: they never start or extend a curve.
* A valid sample with ``|lean| >= exit_lean_rad`` is *in band* (its side is
  the sign of the lean: positive = right). A valid sample below the exit
  threshold ends the current curve.
* A *segment* is a maximal run of in-band samples of the same side in which
  consecutive in-band samples are separated by at most ``max_gap_s`` of gap
  samples. A side change (S-bend) ends the segment even without a sample
  below the exit threshold: the two halves are separate curves, each judged
  on its own. A gap run longer than ``max_gap_s`` ends the segment.
* A segment is a curve if some sample of it reaches ``enter_lean_rad`` and it
  lasts at least ``min_duration_s`` (first to last in-band sample, each sample
  counting ``1/fs``). So the lean must pass the enter threshold to make a
  curve, and once in a curve it is held until the lean drops below the exit
  threshold (hysteresis); the curve's extent runs from the exit-threshold
  crossing on the way in to the one on the way out, which keeps entry and exit
  symmetric as the trapezoid reconstruction of Section 4.2.3 assumes.

Imports numpy, the standard library and :mod:`onboard.errors` only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from onboard.constants import G_MPS2
from onboard.errors import ConfigError, InputError, SignalError

__all__ = [
    "G_MPS2",
    "Curve",
    "CurveChunk",
    "CurveDetector",
    "CurveDetectorConfig",
    "curvature_1pm",
    "detect_curves",
    "ideal_roll_angle_rad",
    "roll_angle_rad",
]

"""Standard gravity in m/s^2, used for curvature from banking."""

_NEWTON_STEPS = 6  # fixed, so every sample gets the same arithmetic in any chunking


@dataclass(frozen=True)
class CurveDetectorConfig:
    """Settings of the curve detector (angles in rad, times in s, speeds in m/s).

    Attributes
    ----------
    enter_lean_rad:
        |lean| a segment must reach somewhere to be a curve (default 10 deg).
    exit_lean_rad:
        |lean| below which a curve ends (default 6 deg); ``0 < exit <= enter``.
    min_duration_s:
        Shortest curve (default 2 s), so that overtaking and parking are not
        curves.
    min_speed_mps:
        Samples slower than this (default 2.5 m/s, the standstill limit of the
        speed bins) have no curvature and count as gaps.
    max_gap_s:
        Longest run of gap samples (NaN, standstill) bridged inside a curve
        (default 0.5 s); a longer run ends the curve.
    tyre_crown_radius_m:
        Radius ``t`` of the tyre cross-section; 0 (default) applies no
        tyre-width correction.
    cog_height_m:
        Height ``h`` of the centre of gravity above ground, used only with
        ``tyre_crown_radius_m > 0``; then ``h > 2 t`` is required.
    """

    enter_lean_rad: float = math.radians(10.0)
    exit_lean_rad: float = math.radians(6.0)
    min_duration_s: float = 2.0
    min_speed_mps: float = 2.5
    max_gap_s: float = 0.5
    tyre_crown_radius_m: float = 0.0
    cog_height_m: float = 0.0

    def __post_init__(self) -> None:
        for name in (
            "enter_lean_rad",
            "exit_lean_rad",
            "min_duration_s",
            "min_speed_mps",
            "max_gap_s",
            "tyre_crown_radius_m",
            "cog_height_m",
        ):
            value = getattr(self, name)
            if not isinstance(value, int | float) or not math.isfinite(value):
                raise ConfigError(f"curve detector: {name} must be a finite number, got {value!r}")
        if not 0.0 < self.exit_lean_rad <= self.enter_lean_rad < math.pi / 2:
            raise ConfigError(
                "curve detector: need 0 < exit_lean_rad <= enter_lean_rad < pi/2 "
                f"(got exit {self.exit_lean_rad}, enter {self.enter_lean_rad}); "
                "angles are in radians"
            )
        if self.min_speed_mps <= 0.0:
            raise ConfigError(
                f"curve detector: min_speed_mps must be > 0 (got {self.min_speed_mps}); "
                "curvature g tan(phi)/v^2 is undefined at standstill"
            )
        if self.min_duration_s < 0.0 or self.max_gap_s < 0.0:
            raise ConfigError("curve detector: min_duration_s and max_gap_s must be >= 0")
        if self.tyre_crown_radius_m < 0.0 or self.cog_height_m < 0.0:
            raise ConfigError("curve detector: tyre_crown_radius_m and cog_height_m must be >= 0")
        if self.tyre_crown_radius_m > 0.0 and self.cog_height_m <= 2.0 * self.tyre_crown_radius_m:
            raise ConfigError(
                "curve detector: the tyre-width correction needs cog_height_m > "
                f"2 * tyre_crown_radius_m (got h={self.cog_height_m}, "
                f"t={self.tyre_crown_radius_m}); set tyre_crown_radius_m = 0 to disable it"
            )


def ideal_roll_angle_rad(
    lean_rad: np.ndarray | float, tyre_crown_radius_m: float, cog_height_m: float
) -> np.ndarray:
    """Roll angle of an ideal zero-width tyre from the measured roll angle.

    Solves ``phi = phi_i + arcsin(t sin(phi_i) / (h - t))`` for ``phi_i``
    (Cossalter, steady turning with a toroidal tyre of crown radius ``t``, CoG
    height ``h``) by six Newton steps from ``phi / (1 + k)``, ``k = t/(h-t)``;
    the residual is below 1e-15 rad for ``|phi| < pi/2`` and ``k <= 0.99``.
    With ``t = 0`` returns the input unchanged (as a float array).

    Parameters are in rad and m; the result is in rad with the sign of the
    input. Requires ``h > 2 t`` when ``t > 0`` (not checked here; the config is).
    """
    phi = np.asarray(lean_rad, dtype=float)
    if tyre_crown_radius_m == 0.0:
        return phi.copy()
    k = tyre_crown_radius_m / (cog_height_m - tyre_crown_radius_m)
    x = phi / (1.0 + k)
    for _ in range(_NEWTON_STEPS):
        ks = k * np.sin(x)
        f = x + np.arcsin(ks) - phi
        fprime = 1.0 + k * np.cos(x) / np.sqrt(1.0 - ks * ks)
        x = x - f / fprime
    return x


def roll_angle_rad(
    ideal_rad: np.ndarray | float, tyre_crown_radius_m: float, cog_height_m: float
) -> np.ndarray:
    """The roll angle a rider holds for an ideal zero-width-tyre roll angle ``phi_i``.

    ``phi = phi_i + arcsin(t sin(phi_i) / (h - t))`` (Cossalter, steady turning with a
    toroidal tyre of crown radius ``t``, CoG height ``h``): the forward relation that
    :func:`ideal_roll_angle_rad` inverts, so a bike simulated with it is read back with
    the same curvature. ``phi_i`` in rad (``tan(phi_i) = v^2 c / g``); returns rad with
    its sign. With ``t = 0`` returns the input unchanged (as a float array). Requires
    ``h > 2 t`` when ``t > 0`` (not checked here).
    """
    phi_i = np.asarray(ideal_rad, dtype=float)
    if tyre_crown_radius_m == 0.0:
        return phi_i.copy()
    k = tyre_crown_radius_m / (cog_height_m - tyre_crown_radius_m)
    return phi_i + np.arcsin(k * np.sin(phi_i))


def curvature_1pm(
    speed_mps: np.ndarray | float,
    lean_rad: np.ndarray | float,
    config: CurveDetectorConfig = CurveDetectorConfig(),
) -> np.ndarray:
    """Path curvature in 1/m from speed (m/s) and banking angle (rad).

    ``c = g tan(phi_i) / v^2`` with ``g = 9.80665 m/s^2``; ``phi_i`` is the
    lean itself unless the config sets a tyre crown radius (see
    :func:`ideal_roll_angle_rad`). Signed like the lean: positive = right turn.
    NaN where speed or lean is not finite, the speed is below
    ``config.min_speed_mps``, or ``|lean| >= pi/2``.
    """
    v = np.asarray(speed_mps, dtype=float)
    phi = np.asarray(lean_rad, dtype=float)
    v, phi = np.broadcast_arrays(v, phi)
    ok = np.isfinite(v) & np.isfinite(phi) & (v >= config.min_speed_mps)
    ok &= np.abs(np.where(ok, phi, 0.0)) < math.pi / 2
    phi_i = ideal_roll_angle_rad(
        np.where(ok, phi, 0.0), config.tyre_crown_radius_m, config.cog_height_m
    )
    vv = np.where(ok, v, 1.0)
    return np.where(ok, G_MPS2 * np.tan(phi_i) / (vv * vv), np.nan)


@dataclass(frozen=True)
class Curve:
    """One detected curve.

    Times are seconds on the detector's clock (``t0_s`` + samples / fs);
    ``end_t_s`` is the end of the last in-band sample. Distances in m from the
    stream's start (NaN speed counts as zero distance). Curvatures in 1/m as
    magnitudes: ``mean_curvature_1pm`` is distance-weighted
    (``sum |c| v / sum v`` over the valid samples, i.e. heading change over
    length, as the trapezoid of Eq. 4.9-4.11 needs); ``mean_speed_mps`` is
    the time mean of the valid samples; ``max_lean_rad`` is a magnitude.
    """

    start_t_s: float
    end_t_s: float
    start_distance_m: float
    length_m: float
    mean_curvature_1pm: float
    max_curvature_1pm: float
    direction: str
    mean_speed_mps: float
    max_lean_rad: float


@dataclass(frozen=True, eq=False)
class CurveChunk:
    """What the detector releases after one ``push`` (or ``finish``).

    ``curves``: curves completed since the last call. ``second_index``: whole
    seconds ``k`` released since the last call, in order (second ``k`` covers
    samples ``[k fs, (k+1) fs)``, i.e. ``[t0 + k, t0 + k + 1)`` s).
    ``mean_abs_curvature_1pm``: for each of them the mean ``|c|`` in 1/m of its
    valid samples that lie in a curve, NaN if none does.
    """

    curves: tuple[Curve, ...]
    second_index: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    mean_abs_curvature_1pm: np.ndarray = field(default_factory=lambda: np.zeros(0))


# Running sums at one sample index: distance, valid speed, |c| v, |c|, valid count.
_Sums = tuple[float, float, float, float, int]


@dataclass
class _Segment:
    start: int
    last: int
    side: int
    has_strong: bool
    max_c: float
    max_lean: float
    at_start: _Sums  # sums at start - 1
    at_last: _Sums  # sums at last
    contrib_next: int  # first second whose per-second contribution is not yet added
    confirmed: bool = False


class CurveDetector:
    """Streaming curve detector (see the module docstring for the definition).

    ``push`` any number of samples at a time; ``finish`` once at the end.
    Concatenating everything returned equals one ``push`` of the whole
    signal followed by ``finish``, exactly, for any chunking: running sums
    are sequential cumulative sums carried across chunks and every reported
    number is a difference of them at fixed sample indices.

    Per-second values are released once every sample of the second is known
    to be in a curve or not: a candidate segment holds back its seconds until
    it is confirmed (enter threshold reached and ``min_duration_s`` elapsed)
    or rejected; confirmed seconds are released as they complete. The partial
    last second is not reported.

    Parameters
    ----------
    fs_hz:
        Sample rate in Hz; a whole number (one result per second needs a
        whole number of samples per second).
    t0_s:
        Time of the first sample in s (e.g. 0 for the log's start).
    config:
        Thresholds and tyre correction.
    """

    def __init__(
        self,
        fs_hz: float,
        t0_s: float = 0.0,
        config: CurveDetectorConfig = CurveDetectorConfig(),
    ) -> None:
        if not isinstance(fs_hz, int | float) or not fs_hz >= 1 or fs_hz != int(fs_hz):
            raise ConfigError(
                f"curve detector: fs_hz must be a whole number of samples per second >= 1, "
                f"got {fs_hz!r}; resample the signals first"
            )
        self._fs = int(fs_hz)
        self._t0 = float(t0_s)
        self._cfg = config
        self._min_samples = max(1, math.ceil(config.min_duration_s * self._fs - 1e-9))
        self._max_gap = math.floor(config.max_gap_s * self._fs + 1e-9)
        self._n = 0
        self._carry: _Sums = (0.0, 0.0, 0.0, 0.0, 0)
        self._prev_idx = -1
        self._prev_side = 0
        self._open: _Segment | None = None
        self._qb: dict[int, tuple[float, int]] = {0: (0.0, 0)}  # |c| sum, count at k fs - 1
        self._acc: dict[int, list[float]] = {}
        self._next_release = 0
        self._curves: list[Curve] = []
        self._out_k: list[int] = []
        self._out_c: list[float] = []
        self._finished = False

    @property
    def fs_hz(self) -> int:
        """Sample rate in Hz."""
        return self._fs

    @property
    def samples_seen(self) -> int:
        """Number of samples pushed so far."""
        return self._n

    def push(self, speed_mps: np.ndarray, lean_rad: np.ndarray) -> CurveChunk:
        """Feed samples (speed in m/s, lean in rad, same length); return what completed."""
        if self._finished:
            raise InputError("curve detector: push after finish; create a new CurveDetector")
        v, phi = _as_signals(speed_mps, lean_rad)
        if v.size:
            self._process(v, phi)
        self._release()
        return self._drain()

    def finish(self) -> CurveChunk:
        """End of stream: close an open curve and release every whole second."""
        if not self._finished:
            if self._open is not None:
                self._close(self._open)
                self._open = None
            self._release()
            self._finished = True
        return self._drain()

    # -- internals -------------------------------------------------------------

    def _process(self, v: np.ndarray, phi: np.ndarray) -> None:
        cfg, fs, n0, m = self._cfg, self._fs, self._n, v.size
        c = curvature_1pm(v, phi, cfg)
        valid = np.isfinite(c)
        absc = np.where(valid, np.abs(c), 0.0)
        absphi = np.where(valid, np.abs(phi), 0.0)
        vvalid = np.where(valid, v, 0.0)
        dist = np.where(np.isfinite(v) & (v > 0.0), v, 0.0) / fs
        d0, v0, w0, q0, c0 = self._carry
        # Prepending the carry keeps np.cumsum strictly sequential across chunks.
        cd = np.cumsum(np.concatenate(([d0], dist)))
        cv = np.cumsum(np.concatenate(([v0], vvalid)))
        cw = np.cumsum(np.concatenate(([w0], absc * vvalid)))
        cq = np.cumsum(np.concatenate(([q0], absc)))
        cc = np.cumsum(np.concatenate(([c0], valid.astype(np.int64))))

        def sums(i_global: int) -> _Sums:
            j = i_global - n0 + 1
            return (float(cd[j]), float(cv[j]), float(cw[j]), float(cq[j]), int(cc[j]))

        for k in range(-(-(n0 + 1) // fs), (n0 + m) // fs + 1):
            self._qb[k] = (float(cq[k * fs - n0]), int(cc[k * fs - n0]))

        vi = np.flatnonzero(valid)
        if vi.size:
            inband = absphi[vi] >= cfg.exit_lean_rad
            sides = np.where(inband, np.where(phi[vi] > 0.0, 1, -1), 0)
            idx = vi + n0
            prev_idx = np.concatenate(([self._prev_idx], idx[:-1]))
            prev_side = np.concatenate(([self._prev_side], sides[:-1]))
            cont = inband & (sides == prev_side) & (idx - prev_idx - 1 <= self._max_gap)
            start_mask = inband & ~cont
            start_mask[0] |= bool(cont[0])
            end_mask = inband & ~np.concatenate((cont[1:], [False]))
            ps, pe = np.flatnonzero(start_mask), np.flatnonzero(end_mask)
            a, b = vi[ps], vi[pe]  # local sample bounds of each piece
            strong = (valid & (absphi >= cfg.enter_lean_rad)).astype(np.int64)
            cs = np.concatenate(([0], np.cumsum(strong)))
            has_strong = cs[b + 1] - cs[a] > 0
            bounds = np.empty(2 * a.size, dtype=np.int64)
            bounds[0::2], bounds[1::2] = a, b + 1
            max_c = np.maximum.reduceat(np.append(absc, 0.0), bounds)[0::2] if a.size else a
            max_l = np.maximum.reduceat(np.append(absphi, 0.0), bounds)[0::2] if a.size else a
            last_open = bool(inband[-1])
            first = 0
            if self._open is not None:
                seg = self._open
                if cont[0]:
                    seg.last = n0 + int(b[0])
                    seg.has_strong = seg.has_strong or bool(has_strong[0])
                    seg.max_c = max(seg.max_c, float(max_c[0]))
                    seg.max_lean = max(seg.max_lean, float(max_l[0]))
                    seg.at_last = sums(seg.last)
                    first = 1
                    if not (last_open and a.size == 1):
                        self._close(seg)
                        self._open = None
                else:
                    self._close(seg)
                    self._open = None
            duration = b - a + 1
            n_closed = a.size - 1 if last_open else a.size
            for p in range(first, a.size):
                is_open = p >= n_closed
                if not is_open and not (has_strong[p] and duration[p] >= self._min_samples):
                    continue  # rejected pieces leave no trace
                s_g, e_g = n0 + int(a[p]), n0 + int(b[p])
                seg = _Segment(
                    start=s_g,
                    last=e_g,
                    side=int(sides[ps[p]]),
                    has_strong=bool(has_strong[p]),
                    max_c=float(max_c[p]),
                    max_lean=float(max_l[p]),
                    at_start=sums(s_g - 1),
                    at_last=sums(e_g),
                    contrib_next=s_g // fs,
                )
                if is_open:
                    self._open = seg
                else:
                    self._close(seg)
            self._prev_idx, self._prev_side = int(idx[-1]), int(sides[-1])

        self._n = n0 + m
        self._carry = sums(self._n - 1)
        tail = self._open
        if tail is not None and self._n - 1 - tail.last > self._max_gap:
            self._close(tail)  # no later sample can continue it
            self._open = None

    def _add(self, k: int, lo_sums: tuple[float, int], hi_sums: tuple[float, int]) -> None:
        acc = self._acc.setdefault(k, [0.0, 0.0])
        acc[0] += hi_sums[0] - lo_sums[0]
        acc[1] += hi_sums[1] - lo_sums[1]

    def _contribute(self, seg: _Segment, k: int, end: int | None) -> None:
        """Add segment ``seg``'s share of second ``k``; ``end`` None = runs past it."""
        fs = self._fs
        lo = seg.start if seg.start >= k * fs else None
        lo_sums = (seg.at_start[3], seg.at_start[4]) if lo is not None else self._qb[k]
        if end is not None and end < (k + 1) * fs - 1:
            hi_sums = (seg.at_last[3], seg.at_last[4])
        else:
            hi_sums = self._qb[k + 1]
        self._add(k, lo_sums, hi_sums)

    def _close(self, seg: _Segment) -> None:
        s, e, fs = seg.start, seg.last, self._fs
        if not (seg.has_strong and e - s + 1 >= self._min_samples):
            return
        for k in range(seg.contrib_next, e // fs + 1):
            self._contribute(seg, k, e)
        seg.contrib_next = e // fs + 1
        d0, v0, w0, _, n_s = seg.at_start
        d1, v1, w1, _, n_e = seg.at_last
        self._curves.append(
            Curve(
                start_t_s=self._t0 + s / fs,
                end_t_s=self._t0 + (e + 1) / fs,
                start_distance_m=d0,
                length_m=d1 - d0,
                mean_curvature_1pm=(w1 - w0) / (v1 - v0),
                max_curvature_1pm=seg.max_c,
                direction="right" if seg.side > 0 else "left",
                mean_speed_mps=(v1 - v0) / (n_e - n_s),
                max_lean_rad=seg.max_lean,
            )
        )

    def _release(self) -> None:
        fs = self._fs
        complete = self._n // fs
        seg = self._open
        if seg is None:
            limit = complete
        else:
            long_enough = seg.last - seg.start + 1 >= self._min_samples
            if not seg.confirmed and seg.has_strong and long_enough:
                seg.confirmed = True
            if seg.confirmed:
                # Everything after seg.last so far is a gap (|c| sums constant),
                # so the second's end gives the same sums as the curve's end would.
                for k in range(seg.contrib_next, complete):
                    self._contribute(seg, k, None)
                seg.contrib_next = max(seg.contrib_next, complete)
                limit = seg.contrib_next
            else:
                limit = seg.start // fs
        for k in range(self._next_release, min(limit, complete)):
            total, count = self._acc.pop(k, (0.0, 0.0))
            self._qb.pop(k, None)
            self._out_k.append(k)
            self._out_c.append(total / count if count else math.nan)
            self._next_release = k + 1

    def _drain(self) -> CurveChunk:
        out = CurveChunk(
            curves=tuple(self._curves),
            second_index=np.asarray(self._out_k, dtype=np.int64),
            mean_abs_curvature_1pm=np.asarray(self._out_c, dtype=float),
        )
        self._curves, self._out_k, self._out_c = [], [], []
        return out


def _as_signals(speed_mps: np.ndarray, lean_rad: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    try:
        v = np.asarray(speed_mps, dtype=float)
        phi = np.asarray(lean_rad, dtype=float)
    except (TypeError, ValueError) as exc:
        raise SignalError(
            f"curve detector: speed and lean must be numeric arrays ({exc})"
        ) from None
    if v.ndim != 1 or phi.ndim != 1 or v.shape != phi.shape:
        raise SignalError(
            "curve detector: speed_mps and lean_rad must be 1-D arrays of the same length, "
            f"got shapes {v.shape} and {phi.shape}"
        )
    return v, phi


def detect_curves(
    speed_mps: np.ndarray,
    lean_rad: np.ndarray,
    fs_hz: float,
    t0_s: float = 0.0,
    config: CurveDetectorConfig = CurveDetectorConfig(),
) -> CurveChunk:
    """Whole-signal curve detection: one ``push`` and ``finish`` of a :class:`CurveDetector`."""
    det = CurveDetector(fs_hz, t0_s, config)
    a = det.push(speed_mps, lean_rad)
    b = det.finish()
    return CurveChunk(
        curves=a.curves + b.curves,
        second_index=np.concatenate((a.second_index, b.second_index)),
        mean_abs_curvature_1pm=np.concatenate((a.mean_abs_curvature_1pm, b.mean_abs_curvature_1pm)),
    )
