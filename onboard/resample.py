"""Uniformly sampled signals and the streaming resampler that makes them.

The data model of decoded signals inside motoprofile and the one place where
raw samples (from a decoded-signal CSV or, later, decoded CAN frames) become
the uniform grid ``t0_s + k / fs_hz`` that the roughness classifier and the
curve detector consume. :mod:`onboard.signals` is the public face (it
re-exports everything here and adds the CSV reader/writer and unit checks).

Rules, each applied per quantity (every quantity has its own time stamps):

- Time: a sample is placed on the time axis only if its time stamp is finite,
  within +-:data:`MAX_TIME_S` (the Unix time of 2100-01-01 in s: no time in s
  is larger, and beyond it float64 no longer resolves a fine grid) and
  strictly greater than every earlier placed time stamp of the same
  quantity. Otherwise it is dropped and counted (``time_not_finite``,
  ``time_out_of_range``, ``time_not_increasing``); a repeated stamp keeps the
  first sample. A clock that jumps back therefore loses samples until it
  passes its last placed time again, and the count says how many. (Readers
  cut a log into rides at long jumps before this, see :mod:`onboard.rides`;
  a single glitched stamp they drop is counted as ``time_jump``.)
- Value: a placed sample whose value is NaN/inf (``not_finite``), below its
  lower limit (``negative`` for speed, else ``out_of_range``) or above its
  upper limit (``out_of_range``) is rejected and counted. It keeps its place
  on the time axis with a NaN value, so no interpolation crosses it: every
  grid point between its neighbours is NaN (never a silently invented value).
  Limits (:data:`LIMITS`): speed 0..100 m/s, suspension +-0.5 m, lean
  +-1.2 rad, latitude +-90 deg, longitude +-180 deg; forces only need to be
  finite.
- Grid: a grid point that falls on a sample takes its value; one between two
  samples is interpolated linearly, unless the two are more than
  ``max_gap_s`` apart: then it is NaN and the gap ``(start_s, end_s)`` (the
  two sample times) is reported. Before a quantity's first sample and after
  its last the quantity is NaN; that is not a gap.
- Streaming: ``t0_s`` is the earliest first sample time of all resampled
  quantities; a grid point is released once every quantity has a sample at or
  after it, so output lags the slowest quantity; :meth:`Resampler.finish`
  releases the rest, up to the latest sample of any quantity. The
  concatenation of all outputs equals (bitwise) the output of one push of
  everything: every grid value depends only on its grid time and its two
  neighbouring samples, and counts and gaps are released by the same rules.
- Bounded output: :meth:`Resampler.iter_push`, :meth:`Resampler.iter_push_quantity`
  and :meth:`Resampler.iter_finish` release the same grid in parts of at most
  ``max_samples`` points, so memory is bounded by the part size even where
  two samples are far apart; their parts concatenate to the output of
  :meth:`Resampler.push` and :meth:`Resampler.finish` (bitwise).
- Rate: ``fs_hz`` is at most :data:`MAX_FS_HZ`.

Imports only numpy, :mod:`onboard.errors` and :mod:`onboard.limits`.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass, field

import numpy as np

from onboard.constants import STANDSTILL_MPS
from onboard.errors import ConfigError, InputError
from onboard.limits import MAX_FS_HZ, MAX_TIME_S

__all__ = [
    "CANONICAL",
    "DEFAULT_MAX_GAP_S",
    "GPS",
    "GPS_MAX_GAP_S",
    "LIMITS",
    "MAX_FS_HZ",
    "MAX_TIME_S",
    "OPTIONAL",
    "REJECTION_REASONS",
    "STANDSTILL_MPS",
    "Resampler",
    "UniformSignals",
    "concat",
    "sample_checks",
]

#: Quantities the classifiers need, SI units (suspension: compression, positive
#: = wheel towards the body; lean: positive = leaning right).
CANONICAL: tuple[str, ...] = ("speed_mps", "susp_front_m", "susp_rear_m", "lean_rad")
#: Quantities a decoded-signal CSV or signal map may add (docs/architecture.md §4.2).
OPTIONAL: tuple[str, ...] = (
    "lat_deg",
    "lon_deg",
    "fx_front_n",
    "fz_front_n",
    "fx_rear_n",
    "fz_rear_n",
)
#: Plausible range (inclusive) of each quantity; a value outside is rejected.
#: Suspension travel of motorcycles is below 0.3 m, racing lean below 1.15 rad.
LIMITS: dict[str, tuple[float, float]] = {
    "speed_mps": (0.0, 100.0),
    "susp_front_m": (-0.5, 0.5),
    "susp_rear_m": (-0.5, 0.5),
    "lean_rad": (-1.2, 1.2),
    "lat_deg": (-90.0, 90.0),
    "lon_deg": (-180.0, 180.0),
    "fx_front_n": (-math.inf, math.inf),
    "fz_front_n": (-math.inf, math.inf),
    "fx_rear_n": (-math.inf, math.inf),
    "fz_rear_n": (-math.inf, math.inf),
}
#: Reasons in ``UniformSignals.rejections`` keys ``"<quantity>/<reason>"``.
REJECTION_REASONS: tuple[str, ...] = (
    "time_not_finite",
    "time_out_of_range",
    "time_not_increasing",
    "time_jump",
    "not_finite",
    "negative",
    "out_of_range",
)
#: Default longest interval between two samples that is still interpolated, s.
DEFAULT_MAX_GAP_S = 0.1
#: GPS columns: often logged slower than the rest, so an empty cell there
#: means "no fix in this row" rather than a rejected sample.
GPS: tuple[str, ...] = ("lat_deg", "lon_deg")
#: Default longest interpolated interval between GPS fixes, s (1 Hz GPS with
#: one missed fix).
GPS_MAX_GAP_S = 2.0


def _grid_time(t0_s: float, k: int, fs_hz: float) -> float:
    # The one formula for grid times (np.arange below uses the same
    # operations), so every chunking computes bitwise the same grid.
    return t0_s + k / fs_hz


@dataclass(frozen=True, eq=False)
class UniformSignals:
    """Signals on the uniform grid ``t0_s + k / fs_hz``, k = 0..n_samples-1.

    Attributes
    ----------
    fs_hz:
        Sample rate, Hz.
    t0_s:
        Time of sample 0, s (NaN only for an empty part released before any
        time was known).
    speed_mps, susp_front_m, susp_rear_m, lean_rad:
        float64 arrays of equal length; NaN where there is no valid data (a
        gap, a rejected sample, or outside the quantity's samples).
    extra:
        Optional channels (names from :data:`OPTIONAL`), same length.
    rejections:
        ``"<quantity>/<reason>"`` -> number of input samples rejected.
    gaps:
        ``(start_s, end_s)`` of each gap in the canonical quantities (the
        sample times either side), sorted by end then start, duplicates of the
        same gap in several quantities listed once.

    ``==`` is identity (``eq=False``): arrays have no single truth value.
    """

    fs_hz: float
    t0_s: float
    speed_mps: np.ndarray
    susp_front_m: np.ndarray
    susp_rear_m: np.ndarray
    lean_rad: np.ndarray
    extra: dict[str, np.ndarray] = field(default_factory=dict)
    rejections: dict[str, int] = field(default_factory=dict)
    gaps: list[tuple[float, float]] = field(default_factory=list)

    def __post_init__(self) -> None:
        if not (math.isfinite(self.fs_hz) and self.fs_hz > 0):
            raise InputError(f"fs_hz must be a positive number of Hz, got {self.fs_hz!r}")
        n = None
        for name in CANONICAL:
            arr = np.asarray(getattr(self, name), dtype=np.float64)
            object.__setattr__(self, name, arr)
            if arr.ndim != 1 or (n is not None and arr.size != n):
                raise InputError(f"{name}: every channel must be 1-D and of the same length")
            n = arr.size
        extra = {}
        for name, values in self.extra.items():
            if name not in OPTIONAL:
                raise InputError(f"extra channel {name!r} is not one of {list(OPTIONAL)}")
            arr = np.asarray(values, dtype=np.float64)
            if arr.ndim != 1 or arr.size != n:
                raise InputError(f"{name}: every channel must be 1-D and of the same length")
            extra[name] = arr
        object.__setattr__(self, "extra", extra)
        if n and not math.isfinite(self.t0_s):
            raise InputError(f"t0_s must be a finite time in s, got {self.t0_s!r}")

    @property
    def n_samples(self) -> int:
        """Number of grid samples."""
        return int(self.speed_mps.size)

    @property
    def duration_s(self) -> float:
        """Time the samples cover, ``n_samples / fs_hz`` in s (adds up under concat)."""
        return self.n_samples / self.fs_hz

    @property
    def t_s(self) -> np.ndarray:
        """Grid times ``t0_s + k / fs_hz`` in s."""
        return self.t0_s + np.arange(self.n_samples, dtype=np.float64) / self.fs_hz

    @property
    def has_motion(self) -> bool:
        """Whether any sample reaches :data:`STANDSTILL_MPS`; if not, nothing is classifiable."""
        return bool(np.any(self.speed_mps >= STANDSTILL_MPS))

    def channel(self, name: str) -> np.ndarray:
        """The array of a canonical or extra quantity by name."""
        if name in CANONICAL:
            return getattr(self, name)
        try:
            return self.extra[name]
        except KeyError:
            raise InputError(
                f"no channel {name!r}; available: {[*CANONICAL, *self.extra]}"
            ) from None


def concat(parts: Iterable[UniformSignals]) -> UniformSignals:
    """Join consecutive parts (e.g. the outputs of a :class:`Resampler`).

    Samples are joined, rejection counts summed and gap lists concatenated.
    All parts need the same ``fs_hz`` and extra channels; non-empty parts must
    follow each other on the grid. ``t0_s`` is that of the first non-empty
    part (of the last part if all are empty).
    """
    parts = list(parts)
    if not parts:
        raise InputError("concat needs at least one part")
    fs_hz = parts[0].fs_hz
    names = sorted(parts[0].extra)
    for p in parts:
        if p.fs_hz != fs_hz:
            raise InputError(f"cannot join parts sampled at {fs_hz} Hz and {p.fs_hz} Hz")
        if sorted(p.extra) != names:
            raise InputError(f"parts have different extra channels: {names} vs {sorted(p.extra)}")
    full = [p for p in parts if p.n_samples]
    t0_s = full[0].t0_s if full else parts[-1].t0_s
    n = 0
    for p in full:
        expected = t0_s + n / fs_hz
        if abs(p.t0_s - expected) > 1e-3 / fs_hz + 8 * np.spacing(abs(expected)):
            raise InputError(
                f"parts are not consecutive: a part starts at {p.t0_s!r} s, expected {expected!r} s"
            )
        n += p.n_samples
    rejections: dict[str, int] = {}
    for p in parts:
        for key, count in p.rejections.items():
            rejections[key] = rejections.get(key, 0) + count

    def join(name: str) -> np.ndarray:
        arrays = [p.channel(name) for p in full]
        return np.concatenate(arrays) if arrays else np.empty(0, dtype=np.float64)

    return _build(
        fs_hz,
        t0_s,
        {q: join(q) for q in (*CANONICAL, *names)},
        rejections,
        [g for p in parts for g in p.gaps],
    )


def _build(
    fs_hz: float,
    t0_s: float,
    channels: Mapping[str, np.ndarray],
    rejections: dict[str, int],
    gaps: list[tuple[float, float]],
) -> UniformSignals:
    n = len(next(iter(channels.values())))

    def get(name: str) -> np.ndarray:
        # A canonical quantity that is not resampled is NaN throughout.
        return channels[name] if name in channels else np.full(n, np.nan)

    return UniformSignals(
        fs_hz=fs_hz,
        t0_s=t0_s,
        speed_mps=get("speed_mps"),
        susp_front_m=get("susp_front_m"),
        susp_rear_m=get("susp_rear_m"),
        lean_rad=get("lean_rad"),
        extra={q: v for q, v in channels.items() if q not in CANONICAL},
        rejections=rejections,
        gaps=gaps,
    )


def sample_checks(
    name: str, t_s: np.ndarray, values: np.ndarray, last_s: float = -math.inf
) -> tuple[np.ndarray, np.ndarray, dict[str, int]]:
    """The time and value rules of the module docstring for samples of ``name``.

    ``last_s``: the latest time already placed (s). Returns the mask of
    placed samples, the mask of samples whose value is rejected (placed or
    not) and the count per reason of :data:`REJECTION_REASONS` (non-zero
    ones only). A pure function, shared with readers that check a whole file
    before resampling it.
    """
    lo, hi = LIMITS[name]
    finite_t = np.isfinite(t_s)
    in_range = finite_t & (np.abs(t_s) <= MAX_TIME_S)
    tt = np.where(in_range, t_s, -np.inf)
    before = np.maximum.accumulate(np.concatenate(([last_s], tt)))[:-1]
    placed = in_range & (t_s > before)
    bad_value = ~np.isfinite(values)
    low = ~bad_value & (values < lo)
    high = ~bad_value & (values > hi)
    reasons: dict[str, int] = {}
    for reason, mask in (
        ("time_not_finite", ~finite_t),
        ("time_out_of_range", finite_t & ~in_range),
        ("time_not_increasing", in_range & ~placed),
        ("not_finite", placed & bad_value),
        ("negative" if lo == 0.0 else "out_of_range", placed & low),
        ("out_of_range", placed & high),
    ):
        k = int(np.count_nonzero(mask))
        if k:
            reasons[reason] = reasons.get(reason, 0) + k
    return placed, bad_value | low | high, reasons


class _Stream:
    """Placed samples of one quantity still needed for future grid points."""

    def __init__(self, name: str, max_gap_s: float) -> None:
        self.name = name
        self.max_gap_s = max_gap_s
        self.t = np.empty(0, dtype=np.float64)
        self.v = np.empty(0, dtype=np.float64)
        self.first_s = math.nan
        self.last_s = -math.inf  # time of the last placed sample

    def ingest(
        self, t_s: np.ndarray, values: np.ndarray, counts: dict[str, int]
    ) -> list[tuple[float, float]]:
        """Validate and append samples; return the gaps they close."""
        placed, bad, reasons = sample_checks(self.name, t_s, values, self.last_s)
        for reason, k in reasons.items():
            key = f"{self.name}/{reason}"
            counts[key] = counts.get(key, 0) + k
        v = values.copy()
        v[bad] = np.nan
        t_new, v_new = t_s[placed], v[placed]
        if not t_new.size:
            return []
        prev = np.concatenate(([self.last_s], t_new))
        if not math.isfinite(self.last_s):
            prev = prev[1:]
            self.first_s = float(t_new[0])
        wide = np.flatnonzero(np.diff(prev) > self.max_gap_s)
        gaps = [(float(prev[i]), float(prev[i + 1])) for i in wide]
        self.t = np.concatenate((self.t, t_new))
        self.v = np.concatenate((self.v, v_new))
        self.last_s = float(t_new[-1])
        return gaps

    def sample(self, g: np.ndarray) -> np.ndarray:
        """Values at grid times ``g`` (all within the retained samples)."""
        out = np.full(g.shape, np.nan)
        t, v = self.t, self.v
        if not t.size:
            return out
        j = np.searchsorted(t, g, side="right") - 1  # t[j] <= g < t[j + 1]
        hit = (j >= 0) & (t[np.maximum(j, 0)] == g)
        out[hit] = v[j[hit]]
        mid = (j >= 0) & ~hit & (j + 1 < t.size)
        jm = j[mid]
        t_l, t_r = t[jm], t[jm + 1]
        dt = t_r - t_l
        val = v[jm] + (v[jm + 1] - v[jm]) * ((g[mid] - t_l) / dt)
        val[dt > self.max_gap_s] = np.nan
        out[mid] = val
        out[np.isnan(out)] = np.nan  # one NaN bit pattern, whatever produced it
        return out

    def drop_before(self, g_next: float) -> None:
        """Forget samples no grid point from ``g_next`` on can need."""
        j = int(np.searchsorted(self.t, g_next, side="right")) - 1
        if j > 0:
            self.t = self.t[j:]
            self.v = self.v[j:]


class Resampler:
    """Streaming resampler from validated raw samples to :class:`UniformSignals`.

    Parameters
    ----------
    fs_hz:
        Output sample rate, Hz.
    max_gap_s:
        Longest interval between two samples that is still interpolated, s;
        one number for all quantities or a mapping name -> seconds (quantities
        it leaves out get :data:`DEFAULT_MAX_GAP_S`).
    quantities:
        Quantities to resample: any of :data:`CANONICAL` and :data:`OPTIONAL`.
        A canonical quantity left out is all NaN in the output and is not
        waited for; one listed but never pushed holds back all output (and
        keeps every sample of the others in memory) until :meth:`finish`.

    See the module docstring for the validation, grid and release rules.
    """

    def __init__(
        self,
        fs_hz: float = 200.0,
        max_gap_s: float | Mapping[str, float] = DEFAULT_MAX_GAP_S,
        quantities: Iterable[str] = CANONICAL,
    ) -> None:
        names = tuple(quantities)
        unknown = [q for q in names if q not in LIMITS]
        if unknown or not names or len(set(names)) != len(names):
            raise ConfigError(
                f"quantities must be distinct names from {[*CANONICAL, *OPTIONAL]}, got {names}"
            )
        if not (math.isfinite(fs_hz) and 0 < fs_hz <= MAX_FS_HZ):
            raise ConfigError(f"fs_hz must be a positive number of Hz up to {MAX_FS_HZ:g}, "
                              f"got {fs_hz!r}")
        gaps = max_gap_s if isinstance(max_gap_s, Mapping) else dict.fromkeys(names, max_gap_s)
        stray = sorted(set(gaps) - set(names))
        if stray:
            raise ConfigError(f"max_gap_s names quantities that are not resampled: {stray}")
        self.fs_hz = float(fs_hz)
        self._streams: dict[str, _Stream] = {}
        for q in names:
            gap = float(gaps.get(q, DEFAULT_MAX_GAP_S))
            if not (math.isfinite(gap) and gap > 0):
                raise ConfigError(f"max_gap_s for {q} must be a positive number of s, got {gap!r}")
            self._streams[q] = _Stream(q, gap)
        self._t0_s = math.nan
        self._k_next = 0
        self._counts: dict[str, int] = {}
        self._gaps: list[tuple[float, float]] = []
        self._finished = False

    @property
    def quantities(self) -> tuple[str, ...]:
        """The resampled quantities, in the order given."""
        return tuple(self._streams)

    def push(self, t_s: np.ndarray, values: Mapping[str, np.ndarray]) -> UniformSignals:
        """Add samples of several quantities that share the time stamps ``t_s`` (s).

        Returns the grid samples this completes (possibly none).
        """
        # Check every array before taking any, so a bad call changes nothing.
        checked = [self._checked(name, t_s, v) for name, v in values.items()]
        for name, t, v in checked:
            self._ingest(name, t, v)
        return self._release(final=False)[0]

    def push_quantity(self, name: str, t_s: np.ndarray, values: np.ndarray) -> UniformSignals:
        """Add samples of one quantity with its own time stamps ``t_s`` (s).

        Returns the grid samples this completes (possibly none).
        """
        self._ingest(*self._checked(name, t_s, values))
        return self._release(final=False)[0]

    def finish(self) -> UniformSignals:
        """Release the remaining grid samples; the resampler takes no more input."""
        self._check_open()
        out = self._release(final=True)[0]
        self._finished = True
        return out

    def iter_push(
        self, t_s: np.ndarray, values: Mapping[str, np.ndarray], max_samples: int
    ) -> Iterator[UniformSignals]:
        """:meth:`push`, its output released in parts of at most ``max_samples`` points.

        The samples are taken at once; the parts are computed as they are
        iterated (take them all before the next push).
        """
        checked = [self._checked(name, t_s, v) for name, v in values.items()]
        for name, t, v in checked:
            self._ingest(name, t, v)
        return self._parts(False, max_samples)

    def iter_push_quantity(
        self, name: str, t_s: np.ndarray, values: np.ndarray, max_samples: int
    ) -> Iterator[UniformSignals]:
        """:meth:`push_quantity` in parts of at most ``max_samples`` points."""
        self._ingest(*self._checked(name, t_s, values))
        return self._parts(False, max_samples)

    def iter_finish(self, max_samples: int) -> Iterator[UniformSignals]:
        """:meth:`finish` in parts of at most ``max_samples`` points."""
        self._check_open()
        self._finished = True
        return self._parts(True, max_samples)

    def _parts(self, final: bool, max_samples: int) -> Iterator[UniformSignals]:
        if max_samples < 1:
            raise ConfigError(f"max_samples must be at least 1, got {max_samples!r}")
        more = True
        while more:
            part, more = self._release(final, max_samples)
            yield part

    def _check_open(self) -> None:
        if self._finished:
            raise InputError("this Resampler is finished; create a new one for more input")

    def _checked(
        self, name: str, t_s: np.ndarray, values: np.ndarray
    ) -> tuple[str, np.ndarray, np.ndarray]:
        self._check_open()
        if name not in self._streams:
            raise InputError(f"{name!r} is not resampled here; quantities are {self.quantities}")
        t = np.asarray(t_s, dtype=np.float64)
        v = np.asarray(values, dtype=np.float64)
        if t.ndim != 1 or v.shape != t.shape:
            raise InputError(
                f"{name}: time stamps and values must be 1-D arrays of the same length,"
                f" got shapes {t.shape} and {v.shape}"
            )
        return name, t, v

    def _ingest(self, name: str, t_s: np.ndarray, values: np.ndarray) -> None:
        gaps = self._streams[name].ingest(t_s, values, self._counts)
        if name in CANONICAL:
            self._gaps.extend(gaps)

    def _release(self, final: bool,
                 limit: int | None = None) -> tuple[UniformSignals, bool]:
        """The next grid samples (at most ``limit``) and whether more are ready."""
        streams = list(self._streams.values())
        started = [s for s in streams if math.isfinite(s.first_s)]
        if math.isnan(self._t0_s) and started and (final or len(started) == len(streams)):
            self._t0_s = min(s.first_s for s in started)
        if len(started) < len(streams) and not final:
            horizon_s = -math.inf  # some quantity has not begun: nothing is final
        elif final:
            horizon_s = max((s.last_s for s in started), default=-math.inf)
        else:
            horizon_s = min(s.last_s for s in streams)
        k_lo = self._k_next
        k_hi = k_lo - 1
        if not math.isnan(self._t0_s) and horizon_s >= self._t0_s:
            k_hi = self._last_k(horizon_s)
        more = False
        if limit is not None and k_hi - k_lo + 1 > limit:
            more = True
            k_hi = k_lo + limit - 1
            # Gaps are released with the last grid point after their end.
            horizon_s = _grid_time(self._t0_s, k_hi, self.fs_hz)
        g = self._t0_s + np.arange(k_lo, k_hi + 1, dtype=np.float64) / self.fs_hz
        values = {s.name: s.sample(g) for s in streams}
        self._k_next = max(k_hi + 1, k_lo)
        if not math.isnan(self._t0_s):
            g_next = _grid_time(self._t0_s, self._k_next, self.fs_hz)
            for s in streams:
                s.drop_before(g_next)
        last = final and not more
        ready = self._gaps if last else [gap for gap in self._gaps if gap[1] <= horizon_s]
        self._gaps = [] if last else [gap for gap in self._gaps if gap[1] > horizon_s]
        counts, self._counts = self._counts, {}
        part = _build(
            self.fs_hz,
            _grid_time(self._t0_s, k_lo, self.fs_hz),
            values,
            counts,
            sorted(set(ready), key=lambda gap: (gap[1], gap[0])),
        )
        return part, more

    def _last_k(self, horizon_s: float) -> int:
        """Largest k with grid time <= horizon_s (horizon_s >= t0_s)."""
        k = max(math.floor((horizon_s - self._t0_s) * self.fs_hz), 0)
        # The product above may round either way; settle it on the grid formula.
        # Times within MAX_TIME_S and rates up to MAX_FS_HZ keep the grid
        # resolved, so a step or two settles it; the bound only guards
        # against a grid that float64 cannot tell apart (never loops forever).
        for _ in range(4):
            if _grid_time(self._t0_s, k + 1, self.fs_hz) > horizon_s:
                break
            k += 1
        for _ in range(4):
            if k <= 0 or _grid_time(self._t0_s, k, self.fs_hz) <= horizon_s:
                break
            k -= 1
        return k
