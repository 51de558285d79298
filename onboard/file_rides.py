"""A measurement file's rides as classified logs: start times, source digests, decoded CSVs.

:func:`classify_decoded_csv` is what ``onboard classify RIDE.csv`` does with a
decoded-signal CSV, for any caller (``motoprofile demo`` classifies its
simulated loads with it): the file's rides (cut at long gaps), each through
the classification chain (:func:`onboard.pipeline.classify_stream`). The
helpers that every input kind of ``onboard classify`` shares are here too:
:func:`ride_start_times` (from the time stamps, a given start, or the file's
modification time), :func:`file_digest` and :func:`ride_digest` (the source
digest a log id is made of).

Imports the standard library; :mod:`onboard` modules (decoded_csv, pipeline,
rides) inside the functions.
"""

from __future__ import annotations

import hashlib
from collections.abc import Sequence
from datetime import UTC, datetime, timedelta
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from onboard.classified_log import ClassifiedLog
    from onboard.pipeline import RideSettings
    from onboard.vehicle import Vehicle

__all__ = ["classify_decoded_csv", "file_digest", "ride_digest", "ride_start_times"]


def ride_start_times(start: datetime | None, src: Path, t_starts_s: Sequence[float],
                     t_end_s: float, notes: list[str]) -> list[datetime]:
    """The UTC start of each ride: from ``start``, Unix-time stamps, or the file's mtime.

    ``t_starts_s``: each ride's first time stamp, s; ``t_end_s``: the last one of
    the file. Rides keep their distance in time from the first. Appends a note
    to ``notes`` when the start is taken from the modification time.
    """
    from onboard.rides import EPOCH_RANGE_S

    t0 = t_starts_s[0]
    if start is None and EPOCH_RANGE_S[0] <= t0 <= EPOCH_RANGE_S[1]:
        return [datetime.fromtimestamp(t, tz=UTC) for t in t_starts_s]
    if start is None:
        notes.append("start time taken from the file's modification time; "
                     "give --start-time to set it")
        mtime = datetime.fromtimestamp(src.stat().st_mtime, tz=UTC)
        start = mtime - timedelta(seconds=max(t_end_s - t0, 0.0))
    return [start + timedelta(seconds=t - t0) for t in t_starts_s]


def ride_digest(digest: str, k: int) -> str:
    """The source digest of ride ``k`` (ride 0: the file's own, as for a one-ride file)."""
    return digest if k == 0 else hashlib.sha256(f"{digest}:ride-{k}".encode()).hexdigest()


def file_digest(files: Sequence[Path]) -> str:
    """sha256 hex of the files' bytes, one after the other."""
    h = hashlib.sha256()
    for f in files:
        with open(f, "rb") as fh:
            while block := fh.read(1 << 20):
                h.update(block)
    return h.hexdigest()


def classify_decoded_csv(src: Path, vehicle: Vehicle, settings: RideSettings, *,
                         fs_hz: float = 200.0, max_gap_s: float = 0.1,
                         ride_gap_s: float | None = None, vehicle_id: str = "unknown-vehicle",
                         start: datetime | None = None,
                         notes: list[str] | None = None) -> list[ClassifiedLog]:
    """The classified logs of a decoded-signal CSV, one per ride.

    Resampled to ``fs_hz`` (Hz), gaps up to ``max_gap_s`` (s) interpolated, a gap of
    ``ride_gap_s`` (s; None: :data:`onboard.limits.RIDE_GAP_S`) starts a new ride;
    ``start`` is the UTC time of the first sample (None: from the time stamps or the
    file's modification time). Notes on the reading go to ``notes``.
    """
    from onboard.decoded_csv import read_decoded_rides
    from onboard.limits import RIDE_GAP_S
    from onboard.pipeline import classify_stream

    notes = [] if notes is None else notes
    decoded = read_decoded_rides(src, fs_hz=fs_hz, max_gap_s=max_gap_s,
                                 ride_gap_s=RIDE_GAP_S if ride_gap_s is None else ride_gap_s)
    notes.extend(decoded.notes)
    rides = decoded.rides
    starts = ride_start_times(start, src, [r.t_start_s for r in rides], rides[-1].t_end_s,
                              notes)
    digest = file_digest([src])
    return [classify_stream(ride.chunks(), vehicle, fs_hz=fs_hz, vehicle_id=vehicle_id,
                            start_time=t, source_digest=ride_digest(digest, k),
                            settings=settings)
            for k, (ride, t) in enumerate(zip(rides, starts, strict=True))]
