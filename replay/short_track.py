"""The damage-equivalent short track as one road, and the check that it keeps its promise.

:func:`replay.equivalent.select_equivalent` picks segments; this module
lays them out as one road a test rider (or an MBS model) can ride from
start to end, and rides it again with the built-in load model.

Layout (:func:`layout_short_track`)
-----------------------------------
Selected segments that are neighbours on their track are merged into one
*piece* (the road is continuous there: nothing to join). The pieces follow
one another in the order of the selection (tracks as given, segments in
track order), with

- one flat **run-in** of ``run_m`` before the first piece and one flat
  **run-out** of ``run_m`` after the last (thesis Fig. 3.12 puts flat pieces
  around every segment, but only to simulate each segment alone);
- a **join** between two pieces: first the road that followed the first
  piece on its track, for one wheelbase (so the front wheel rides the real
  road until the rear wheel has left the piece), then a cross-fade of
  ``blend_m`` from that road into the road that came before the second
  piece, ``z = (1 - w) z_after + w (z_before + offset)`` with the raised
  cosine ``w = (1 - cos(pi x / blend_m)) / 2``. ``w`` and its slope are 0 at
  the start and 1 and 0 at the end, so height *and* slope are continuous
  at both ends (no steps: only road the tracks really have, faded into each
  other); the constant ``offset`` (carried on to everything after) puts the
  mean height of both roads level over the fade. Run-in and run-out fade
  the same way from and to a flat level. Where a track's road ends (or
  starts) the fade continues it by point reflection, which keeps height and
  slope continuous too.
- Ridden at the segments' speeds, a join must also leave room to change
  speed: at most ``accel_mps2`` (default: half the hardest acceleration or
  braking of the original rides, :func:`default_join_accel_mps2`), so a join
  is at least
  ``|v_b^2 - v_a^2| / (2 accel_mps2)`` long and its fade lengthens to fit.

The written length is therefore exactly the selected length plus the joins
plus one run-in and one run-out (:attr:`ShortTrack.length_m`).

Verification (:func:`verify_short_track`)
-----------------------------------------
The written road is ridden by :func:`replay.loads.simulate_loads` at the
original speeds on the pieces (the speed as a function of the rear wheel's
position) and with constant acceleration over the joins, sampled at the
original loads' rate. Per load the pseudo-damage of the whole short ride
(rainflow of the whole signal, repeated residue) is divided by that of the
original rides (each track a ride of its own, summed): the share of the
original damage the short track really reproduces. Cycles that span
segments, which the segment damages of Eq. 3.4-3.6 cannot see, and the
loads of the joins are both in it; the joins' part is reported as well
(the short ride's damage minus that of its loads on the pieces alone,
joined end to end). The selection promised ``share >= p`` for every load; the promise is
*kept* when the verified share is at least ``p - tolerance``.

Imports numpy, :mod:`onboard.durability` and :mod:`replay` (errors, load model).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from replay.errors import ShortTrackError
from replay.loads.model import LoadModel, simulate_loads

__all__ = [
    "DEFAULT_BLEND_M",
    "DEFAULT_RUN_M",
    "DEFAULT_TOLERANCE",
    "LoadCheck",
    "Piece",
    "ShortTrack",
    "ShortTrackError",
    "Span",
    "TrackSource",
    "default_join_accel_mps2",
    "layout_short_track",
    "merge_segments",
    "ride_profile",
    "verify_short_track",
]

#: Length of the cross-fade of a join, m (a few wheelbases: long enough that
#: the height difference of the two roads fades in over more than the
#: bike's pitch wavelength at town speeds, short against a 15 m segment).
DEFAULT_BLEND_M = 5.0
#: Flat run-in before the first piece and run-out after the last, m.
DEFAULT_RUN_M = 10.0
#: How far below p a verified share may fall with the promise still kept.
DEFAULT_TOLERANCE = 0.05
#: A load whose original rides vary by less than this (in the load's unit, N
#: for forces) carries no fatigue damage to keep: its pseudo-damage is
#: rounding noise (a longitudinal force at constant speed, say), and a share of
#: noise by noise says nothing. Such a load is kept, with no share.
NEGLIGIBLE_RANGE = 1e-3
#: Speeds below this (m/s) are ridden at it: a distance-based profile cannot stand still.
_MIN_SPEED_MPS = 0.5


@dataclass(frozen=True)
class TrackSource:
    """One original track: its road and, for speeds and verification, its ride.

    ``road_s_m``/``road_z_m``: elevation (m) over distance from the road's
    start (m). ``ride_s_m``/``ride_speed_mps``: the rear wheel's distance
    from the road's start (m) and the speed there (m/s), or ``None``.
    ``road_c_1pm``: the reference line's curvature (1/m) on ``road_s_m``, or
    ``None`` for a straight road.
    """

    name: str
    road_s_m: np.ndarray
    road_z_m: np.ndarray
    ride_s_m: np.ndarray | None = None
    ride_speed_mps: np.ndarray | None = None
    road_c_1pm: np.ndarray | None = None

    def curvature_at(self, s_m: np.ndarray) -> np.ndarray:
        """Curvature in 1/m at distances ``s_m`` (the end values beyond the ends)."""
        x = np.asarray(s_m, dtype=np.float64)
        if self.road_c_1pm is None:
            return np.zeros(x.shape)
        return np.interp(x, self.road_s_m, self.road_c_1pm)

    def road_at(self, s_m: np.ndarray) -> np.ndarray:
        """Elevation in m at distances ``s_m``; point-reflected beyond both ends."""
        s, z = self.road_s_m, self.road_z_m
        x = np.asarray(s_m, dtype=np.float64)
        lo, hi = float(s[0]), float(s[-1])
        out = np.interp(np.clip(x, lo, hi), s, z)
        before, after = x < lo, x > hi
        if before.any():
            out[before] = 2 * z[0] - np.interp(np.minimum(2 * lo - x[before], hi), s, z)
        if after.any():
            out[after] = 2 * z[-1] - np.interp(np.maximum(2 * hi - x[after], lo), s, z)
        return out

    def speed_at(self, s_m: np.ndarray) -> np.ndarray:
        """Speed of the original ride (m/s) with the rear wheel at ``s_m`` (m)."""
        if self.ride_s_m is None or self.ride_speed_mps is None:
            raise ShortTrackError(f"track {self.name}: no speeds to ride the short track at")
        return np.interp(s_m, self.ride_s_m, self.ride_speed_mps)


@dataclass(frozen=True)
class Piece:
    """Neighbouring selected segments of one track, merged.

    ``start_m``/``end_m``: the rear wheel's span on the track (m from the
    road's start); ``segments``: their names, in order.
    """

    track: str
    segments: tuple[str, ...]
    start_m: float
    end_m: float

    @property
    def length_m(self) -> float:
        """Length of the span in m."""
        return self.end_m - self.start_m


@dataclass(frozen=True)
class Span:
    """A stretch of the short track: ``kind`` is piece, join, run-in or run-out.

    ``start_m``/``end_m`` are positions on the short track (m); ``piece``
    is the index of the piece (for pieces) or of the piece before the join.
    """

    kind: str
    start_m: float
    end_m: float
    piece: int


@dataclass(frozen=True)
class ShortTrack:
    """The laid-out short track: elevation on a grid, spans and the ride's speeds.

    ``z_m`` holds the elevation in m at ``k ds_m``; ``speed_s_m`` and
    ``speed_mps`` the speed (m/s) over the rear wheel's position (m), or
    ``None`` when no speeds were given; ``accel_mps2`` the joins' limit on
    acceleration and braking (``None`` without speeds); ``curvature_1pm`` the
    reference line's curvature (1/m) on the elevation's grid: the pieces'
    own, cross-faded over the joins like the elevation, 0 on the flat run-in
    and run-out.
    """

    ds_m: float
    z_m: np.ndarray
    pieces: tuple[Piece, ...]
    spans: tuple[Span, ...]
    speed_s_m: np.ndarray | None
    speed_mps: np.ndarray | None
    accel_mps2: float | None = None
    curvature_1pm: np.ndarray | None = None

    @cached_property
    def _heading_grid_rad(self) -> np.ndarray:
        # The curvature integrated from 0 at the start, once (write_crg asks per block).
        c = self.curvature_1pm if self.curvature_1pm is not None else np.zeros(self.z_m.size)
        return np.concatenate([[0.0], np.cumsum(0.5 * (c[1:] + c[:-1]) * self.ds_m)])

    def heading_rad(self, u0_m: float, du_m: float, count: int) -> np.ndarray:
        """Heading in rad at ``u0 + k du`` (the curvature integrated from 0 at the start)."""
        phi = self._heading_grid_rad
        grid = np.arange(phi.size) * self.ds_m
        return np.interp(u0_m + np.arange(count) * du_m, grid, phi)

    @property
    def length_m(self) -> float:
        """Length of the road in m (first to last grid point)."""
        return (self.z_m.size - 1) * self.ds_m

    def span_length_m(self, kind: str) -> float:
        """Total length in m of the spans of one kind."""
        return sum(s.end_m - s.start_m for s in self.spans if s.kind == kind)


def merge_segments(selected: Sequence[Mapping[str, str]], segment_m: float,
                   ride_end_m: Mapping[str, float]) -> list[Piece]:
    """Merge selected segments that are neighbours on their track into pieces.

    ``selected`` in the selection's order (``{"track", "segment"}`` with
    segment ``k`` covering ``[k L, (k + 1) L)`` of the rear wheel's
    distance, as :func:`replay.equivalent.segment_damage` cuts);
    ``ride_end_m`` where each track's ride ends (its last segment is shorter).
    """
    pieces: list[Piece] = []
    for key in selected:
        track = key["track"]
        try:
            k = int(key["segment"])
        except ValueError:
            raise ShortTrackError(f"segment {key['segment']!r} of track {track} is not a "
                                  "segment number of --segment-m cutting") from None
        start = k * segment_m
        end = min((k + 1) * segment_m, ride_end_m[track])
        last = pieces[-1] if pieces else None
        if last is not None and last.track == track and abs(last.end_m - start) < 1e-9:
            pieces[-1] = Piece(track, (*last.segments, key["segment"]), last.start_m, end)
        else:
            pieces.append(Piece(track, (key["segment"],), start, end))
    return pieces


def _join_weight(n: int, n_wheelbase: int) -> np.ndarray:
    """Weight of the road that comes next over a join of ``n`` samples.

    0 for the first wheelbase (the front wheel still rides the road after
    the piece), then a raised cosine to 1 at the last sample.
    """
    w = np.zeros(n)
    first = min(n_wheelbase, n - 1)
    w[first:] = _fade(n - first)
    return w


def _fade(n: int) -> np.ndarray:
    """Raised cosine from 0 to 1 over ``n`` samples (both ends included)."""
    if n < 2:
        return np.ones(n)
    return 0.5 - 0.5 * np.cos(np.pi * np.linspace(0.0, 1.0, n))


def layout_short_track(pieces: Sequence[Piece], sources: Mapping[str, TrackSource],
                       ds_m: float, wheelbase_m: float, *, blend_m: float = DEFAULT_BLEND_M,
                       run_m: float = DEFAULT_RUN_M, accel_mps2: float | None = None
                       ) -> ShortTrack:
    """Lay pieces out as one road (see the module docstring).

    ``accel_mps2`` bounds the speed change over a join; ``None`` takes
    :func:`default_join_accel_mps2` of the pieces' tracks. Without speeds
    (a source with ``ride_s_m`` None) joins are ``wheelbase_m + blend_m``.
    """
    if not pieces:
        raise ShortTrackError("no segments selected: nothing to lay out")
    if not (ds_m > 0 and blend_m >= ds_m and run_m >= 0):
        raise ShortTrackError(f"need ds > 0, a fade of at least one grid step and run >= 0 "
                              f"(got ds {ds_m}, fade {blend_m}, run {run_m} m)")
    with_speed = all(sources[p.track].ride_s_m is not None for p in pieces)
    if with_speed and accel_mps2 is None:
        accel_mps2 = default_join_accel_mps2([sources[name] for name in
                                              dict.fromkeys(p.track for p in pieces)])
    if accel_mps2 is not None and not accel_mps2 > 0:
        raise ShortTrackError(f"the joins' acceleration must be > 0 m/s^2, got {accel_mps2}")
    step = wheelbase_m + blend_m  # a join: one wheelbase of the road after, then the fade

    def samples(length_m: float) -> int:
        return max(1, round(length_m / ds_m))

    parts: list[np.ndarray] = []
    curves: list[np.ndarray] = []
    spans: list[Span] = []
    speed_s: list[np.ndarray] = []
    speed_v: list[np.ndarray] = []
    pos = [0]  # grid samples laid so far (the next sample's index)

    def lay(kind: str, z: np.ndarray, piece: int, v: np.ndarray | None,
            c: np.ndarray) -> None:
        start = pos[0]
        parts.append(z)
        curves.append(c)
        pos[0] += z.size
        spans.append(Span(kind, start * ds_m, pos[0] * ds_m, piece))
        if v is not None:
            speed_s.append((start + np.arange(z.size)) * ds_m)
            speed_v.append(v)

    def speed_change_m(va: float, vb: float) -> float:
        if accel_mps2 is None:
            return 0.0
        return abs(vb * vb - va * va) / (2.0 * accel_mps2)

    def ramp(va: float, vb: float, n: int) -> np.ndarray:
        # Constant acceleration: v^2 linear in distance.
        return np.sqrt(np.maximum(va * va + (vb * vb - va * va) * (np.arange(n) + 0.5) / n, 0))

    first = pieces[0]
    src = sources[first.track]
    v_first = float(src.speed_at(np.array(first.start_m))) if with_speed else None
    n_fade = samples(blend_m)
    before = src.road_at(first.start_m - (n_fade - np.arange(n_fade)) * ds_m)
    level = float(np.mean(before))
    n_run = samples(run_m) if run_m > 0 else 0
    run_in = np.concatenate([np.full(n_run, level),
                             level + _fade(n_fade) * (before - level)])
    c_in = np.concatenate([np.zeros(n_run), _fade(n_fade) * src.curvature_at(
        first.start_m - (n_fade - np.arange(n_fade)) * ds_m)])
    lay("run-in", run_in, 0, None if v_first is None else np.full(run_in.size, v_first), c_in)
    offset = 0.0
    for i, piece in enumerate(pieces):
        src = sources[piece.track]
        n = samples(piece.length_m)
        grid = piece.start_m + np.arange(n) * ds_m
        lay("piece", src.road_at(grid) + offset, i, src.speed_at(grid) if with_speed else None,
            src.curvature_at(grid))
        end = piece.start_m + n * ds_m
        v_end = float(src.speed_at(np.array(end))) if with_speed else 0.0
        if i + 1 == len(pieces):  # run-out: fade to a flat level, then flat
            n_join = samples(step)
            after = src.road_at(end + np.arange(n_join) * ds_m) + offset
            w = _join_weight(n_join, samples(wheelbase_m))
            level = float(np.mean(after[w > 0]))
            z_out = np.concatenate([(1.0 - w) * after + w * level, np.full(n_run + 1, level)])
            c_out = np.concatenate([(1.0 - w) * src.curvature_at(end + np.arange(n_join) * ds_m),
                                    np.zeros(n_run + 1)])
            lay("run-out", z_out, i, np.full(z_out.size, v_end) if with_speed else None, c_out)
            break
        nxt = pieces[i + 1]
        nsrc = sources[nxt.track]
        v_next = float(nsrc.speed_at(np.array(nxt.start_m))) if with_speed else 0.0
        length = max(step, speed_change_m(v_end, v_next))
        gap_m = nxt.start_m - end
        if nxt.track == piece.track and 0.0 <= gap_m <= length:
            # The road between them is no longer than a join would be: ride it.
            grid = end + np.arange(max(1, round(gap_m / ds_m))) * ds_m
            lay("join", src.road_at(grid) + offset, i, src.speed_at(grid) if with_speed else None,
                src.curvature_at(grid))
            continue
        n_join = samples(length)
        after = src.road_at(end + np.arange(n_join) * ds_m) + offset
        into = nsrc.road_at(nxt.start_m - (n_join - np.arange(n_join)) * ds_m)
        w = _join_weight(n_join, samples(wheelbase_m))
        fade = w > 0
        shift = float(np.mean(after[fade] - into[fade]))  # both roads level over the fade
        c_join = ((1.0 - w) * src.curvature_at(end + np.arange(n_join) * ds_m)
                  + w * nsrc.curvature_at(nxt.start_m - (n_join - np.arange(n_join)) * ds_m))
        lay("join", (1.0 - w) * after + w * (into + shift), i,
            ramp(v_end, v_next, n_join) if with_speed else None, c_join)
        offset = shift
    z = np.concatenate(parts)
    last = spans[-1]
    spans[-1] = Span(last.kind, last.start_m, (z.size - 1) * ds_m, last.piece)
    z = z - z[0]
    return ShortTrack(
        ds_m=ds_m, z_m=z, pieces=tuple(pieces), spans=tuple(spans),
        speed_s_m=np.concatenate(speed_s) if with_speed else None,
        speed_mps=np.concatenate(speed_v) if with_speed else None,
        accel_mps2=accel_mps2 if with_speed else None,
        curvature_1pm=(np.concatenate(curves)
                       if any(sources[p.track].road_c_1pm is not None for p in pieces) else None))


def default_join_accel_mps2(sources: Sequence[TrackSource]) -> float:
    """Half the hardest acceleration or braking of the original rides, m/s^2 (at least 0.5).

    Half, so that a join's speed change is a longitudinal load cycle of at
    most half the rides' largest: (1/2)^beta, 3 % of its damage at beta 5.
    At the hardest the joins' cycles come to dominate the longitudinal
    loads' damage (on the demo's track they added 15-60 % to F_x).
    """
    hardest = 0.0
    for src in sources:
        s, v = src.ride_s_m, src.ride_speed_mps
        if s is None or v is None or s.size < 2:
            continue
        ds = np.diff(s)
        ok = ds > 1e-6
        a = 0.5 * np.diff(v * v)[ok] / ds[ok]  # a = d(v^2 / 2) / ds
        hardest = max(hardest, float(np.max(np.abs(a), initial=0.0)))
    return max(0.5 * hardest, 0.5)


def ride_profile(track: ShortTrack) -> tuple[np.ndarray, np.ndarray]:
    """Times (s) and speeds (m/s) that ride the short track at its speeds.

    The time to each grid position is the distance over the mean speed of
    each step (speeds below 0.5 m/s are ridden at 0.5 m/s).
    """
    if track.speed_s_m is None or track.speed_mps is None:
        raise ShortTrackError("the short track has no speeds: give each track's ride "
                              "(LOADS.csv with speed_mps)")
    v = np.maximum(track.speed_mps, _MIN_SPEED_MPS)
    dt = 2.0 * np.diff(track.speed_s_m) / (v[1:] + v[:-1])
    return np.concatenate([[0.0], np.cumsum(dt)]), v


@dataclass(frozen=True)
class LoadCheck:
    """One load of the verification: pseudo-damages (load unit^beta) and shares.

    ``d_short``: the whole short ride's; ``d_original``: the original
    rides' (summed over tracks); ``share``: their quotient; ``d_pieces``:
    the short ride's loads on the pieces alone, joined end to end;
    ``d_joins = d_short - d_pieces``, what the joins, run-in and run-out
    add, and ``joins_share`` that part of ``d_short``; ``kept``: ``share
    >= p - tolerance``. ``share`` is ``None`` (and ``kept`` true) for a load
    whose original rides vary by less than :data:`NEGLIGIBLE_RANGE`.
    """

    load: str
    p: float
    d_short: float
    d_original: float
    share: float | None
    d_pieces: float
    d_joins: float
    joins_share: float
    kept: bool


def verify_short_track(track: ShortTrack, road_z_m: np.ndarray, model: LoadModel,
                       originals: Sequence[Mapping[str, np.ndarray]],
                       p: Mapping[str, float], *, fs_hz: float, beta: float = 5.0,
                       tolerance: float = DEFAULT_TOLERANCE,
                       curvature_1pm: np.ndarray | None = None
                       ) -> tuple[list[LoadCheck], dict[str, np.ndarray]]:
    """Ride the written road (``road_z_m`` on ``track``'s grid) and compare damages.

    ``curvature_1pm``: the written road's curvature on the same grid (the
    load model corners there as on the original rides); ``None`` takes the
    track's own.

    ``originals``: the columns of each original ride (a column per load
    named in ``p``); ``fs_hz``: their sample rate (the short ride is
    sampled alike, at the nearest rate that divides the model's step rate).
    Returns the checks in the order of ``p`` and the short ride's columns.
    """
    from onboard.durability import damage

    t, v = ride_profile(track)
    step_hz = 1.0 / model.step_s
    fs = step_hz / max(1, round(step_hz / fs_hz))
    s = np.arange(road_z_m.size) * track.ds_m
    curvature = track.curvature_1pm if curvature_1pm is None else curvature_1pm
    ride = simulate_loads(model, s, road_z_m, t, v, out_fs_hz=fs, until_road_end=True,
                          curvature_1pm=curvature)
    cols = ride.columns
    rear = cols["s_m"]
    bounds = np.searchsorted(rear, [sp.start_m for sp in track.spans[1:]])
    pieces_of = np.split(np.arange(rear.size), bounds)
    on_pieces = np.concatenate([idx for idx, sp in zip(pieces_of, track.spans, strict=True)
                                if sp.kind == "piece"])
    out = []
    for load, p_n in p.items():
        x = cols[load]
        d_short = damage(x, beta=beta).damage
        d_pieces = damage(x[on_pieces], beta=beta).damage if on_pieces.size > 1 else 0.0
        d_orig = sum(damage(np.asarray(o[load], np.float64), beta=beta).damage
                     for o in originals)
        spread = max(float(np.ptp(o[load])) if np.size(o[load]) else 0.0 for o in originals)
        share = d_short / d_orig if d_orig > 0 and spread >= NEGLIGIBLE_RANGE else None
        joins = d_short - d_pieces
        out.append(LoadCheck(load, float(p_n), float(d_short), float(d_orig), share,
                             float(d_pieces), float(joins),
                             float(joins / d_short) if d_short > 0 else 0.0,
                             share is None or bool(share >= p_n - tolerance)))
    return out, cols
