"""A customer profile laid out as one continuous virtual track (thesis Section 4.2.3).

The per-second records of a ``motoprofile.customer-profile/1`` document
(:mod:`onboard.customer_profile`) become road segments: each record covers
the distance travelled in it with its class, one after the other along the
track, in time order. The curves are placed on the same distance axis, log
by log: a curve's distance from the start of its log (its
``start_distance_m`` minus the log's ``distance_offset_m``) is added to where
that log's records start on the track, so a log whose records add up to a
little less or more than its odometer does not shift the curves of the logs
after it.

What is repaired, and reported in :attr:`Track.warnings`:

- records without a class (``null`` with a reason: gap, edge, acceleration,
  too few bands) that moved take the class of the record before them (the
  first ones that of the first classified record);
- missing seconds (a jump of ``t_s`` by more than 1 s inside a log): their
  distance is unknown and left out, the track simply continues;
- records without distance (standstill) add nothing;
- bad curves: see :func:`replay.trajectory.plan_curves`.

Refused with :class:`replay.errors.TrackInputError`: an unknown class
letter, a negative or non-finite distance, a profile without records, without
distance or without a single classified second.

Imports numpy, :mod:`onboard` (customer profile, ISO 8608 classes, curve
record, the road's class layout) and :mod:`replay` modules below it.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, replace

import numpy as np

from onboard.curves import Curve
from onboard.customer_profile import CustomerProfile
from onboard.iso8608 import CLASSES
from onboard.simulation.road import ClassLayout
from replay.errors import TrackInputError
from replay.trajectory import (
    DEFAULT_MAX_CURVATURE_1PM,
    DEFAULT_MIN_CURVE_M,
    CurveIssue,
    Trajectory,
)

__all__ = ["Track", "track_from_profile"]


@dataclass(frozen=True, eq=False)
class Track:
    """A virtual track: classes along the distance, and the trajectory.

    Attributes
    ----------
    vehicle_id:
        Whose profile it was built from.
    layout:
        ISO 8608 class of each stretch (:class:`onboard.simulation.road.ClassLayout`).
    trajectory:
        Straights and trapezoid curves (:class:`replay.trajectory.Trajectory`).
    curve_issues:
        Curves that were repaired or dropped.
    warnings:
        What else was repaired, one sentence each.
    filled_m:
        Distance in m whose class was taken from a neighbouring record.
    """

    vehicle_id: str
    layout: ClassLayout
    trajectory: Trajectory
    curve_issues: tuple[CurveIssue, ...] = ()
    warnings: tuple[str, ...] = ()
    filled_m: float = 0.0

    @property
    def length_m(self) -> float:
        """Track length in m."""
        return self.layout.length_m

    def class_distance_m(self) -> dict[str, float]:
        """Distance in m of each class A..H on the track."""
        lengths = np.diff(self.layout.boundaries_m)
        return {c: float(lengths[self.layout.class_index == k].sum())
                for k, c in enumerate(CLASSES)}


def _records(profile: CustomerProfile) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    recs = profile.seconds
    if not recs:
        raise TrackInputError(f"customer profile {profile.vehicle_id!r} has no per-second "
                              "records: nothing to build a track from")
    dist = np.array([r.distance_m for r in recs], dtype=np.float64)
    bad = np.flatnonzero(~np.isfinite(dist) | (dist < 0))
    if bad.size:
        k = int(bad[0])
        raise TrackInputError(f"{bad.size} records have a negative or non-finite distance_m "
                              f"(first: record {k}, t = {recs[k].t_s} s, {dist[k]!r} m); fix the "
                              "profile")
    unknown = [(k, r.road_class) for k, r in enumerate(recs)
               if r.road_class is not None and r.road_class not in CLASSES]
    if unknown:
        k, c = unknown[0]
        raise TrackInputError(f"{len(unknown)} records have an unknown road class (first: "
                              f"record {k}, t = {recs[k].t_s} s, class {c!r}); classes are "
                              f"{', '.join(CLASSES)} or null")
    cls = np.array([-1 if r.road_class is None else CLASSES.index(r.road_class) for r in recs])
    t = np.array([r.t_s for r in recs], dtype=np.float64)
    return t, dist, cls


def _fill(cls: np.ndarray, dist: np.ndarray, warnings: list[str]) -> tuple[np.ndarray, float]:
    known = np.flatnonzero(cls >= 0)
    if known.size == 0:
        raise TrackInputError("the profile has no classified second (every class is null); "
                              "there is no road class to rebuild")
    missing = (cls < 0) & (dist > 0)
    filled_m = float(dist[missing].sum())
    # Forward fill: each record takes the last known class before it; the
    # records before the first known one take that one.
    last = np.maximum.accumulate(np.where(cls >= 0, np.arange(cls.size), -1))
    idx = np.where(last >= 0, last, known[0])
    if missing.any():
        warnings.append(f"{int(missing.sum())} records without a class ({filled_m:.0f} m) took "
                        "the class of the record before them")
    return cls[idx], filled_m


def _gaps(profile: CustomerProfile, t: np.ndarray, warnings: list[str]) -> None:
    sizes = [g.seconds for g in profile.logs] or [t.size]
    starts = np.concatenate(([0], np.cumsum(sizes)))
    count, missing, first = 0, 0.0, None
    for a, b in itertools.pairwise(starts):
        step = np.diff(t[a:b])
        jump = np.flatnonzero(step > 1.0 + 1e-6)
        if jump.size:
            count += jump.size
            missing += float(np.sum(step[jump] - 1.0))
            first = t[a + jump[0]] if first is None else first
    if count:
        warnings.append(f"{count} gaps in the per-second records ({missing:.0f} s missing, first "
                        f"after t = {first} s): their distance is unknown and left out")


def _place_curves(profile: CustomerProfile, ends_m: np.ndarray) -> list[Curve]:
    """Curves moved onto the track's distance axis, log by log (see the module docstring)."""
    if not profile.logs:
        return list(profile.curves)
    sizes = [g.seconds for g in profile.logs]
    first_record = np.concatenate(([0], np.cumsum(sizes)))[:-1]
    log_start = np.concatenate(([0.0], ends_m))[first_record]
    t_starts = np.array([g.t_offset_s for g in profile.logs])
    out = []
    for c in profile.curves:
        k = int(np.clip(np.searchsorted(t_starts, c.start_t_s, side="right") - 1, 0,
                        len(profile.logs) - 1))
        shift = float(log_start[k]) - profile.logs[k].distance_offset_m
        out.append(replace(c, start_distance_m=c.start_distance_m + shift))
    return out


def track_from_profile(profile: CustomerProfile, *, min_curve_m: float = DEFAULT_MIN_CURVE_M,
                       max_curvature_1pm: float = DEFAULT_MAX_CURVATURE_1PM) -> Track:
    """Lay a customer profile out as a virtual track (see the module docstring)."""
    warnings: list[str] = []
    t, dist, cls = _records(profile)
    _gaps(profile, t, warnings)
    cls, filled_m = _fill(cls, dist, warnings)
    ends = np.cumsum(dist)
    length = float(ends[-1])
    if not (math.isfinite(length) and length > 0):
        raise TrackInputError("the profile covers no distance (every record has distance_m 0)")
    moving = dist > 0
    seg_cls = cls[moving]
    seg_end = ends[moving]
    # One segment per run of equal classes.
    last_of_run = np.concatenate((seg_cls[1:] != seg_cls[:-1], [True]))
    boundaries = np.concatenate(([0.0], seg_end[last_of_run]))
    layout = ClassLayout(boundaries, seg_cls[last_of_run])
    curves = _place_curves(profile, ends)
    trajectory, issues = Trajectory.from_curves(length, curves, min_length_m=min_curve_m,
                                                max_curvature_1pm=max_curvature_1pm)
    if issues:
        kinds = sorted({i.problem for i in issues})
        warnings.append(f"{len(issues)} curves repaired or dropped ({', '.join(kinds)}); see "
                        "curve_issues")
    return Track(profile.vehicle_id, layout, trajectory, issues, tuple(warnings), filled_m)
