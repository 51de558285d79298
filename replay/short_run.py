"""``replay equivalent -o``: write the short track as OpenCRG and ride it again.

Reads the original roads (OpenCRG, the long section a bike rides), lays the
selected segments out with :func:`replay.short_track.layout_short_track`,
writes the road, reads it back and, unless told not to, verifies it with
:func:`replay.short_track.verify_short_track` on what the file holds
(float32 heights). Returns the additions to the ``replay equivalent --json``
document::

    "written_length_m": L,
    "written": {"path", "length_m", "original_length_m", "length_share",
                "pieces", "segments", "selected_m", "joins", "joins_m",
                "run_in_m", "run_out_m", "join_m", "join_accel_mps2",
                "layout": [{"track", "segments": [first, last], "from_m",
                            "to_m", "at_m"}]},
    "verified": {"<load>": {"share", "d_short", "d_original", "p",
                            "d_pieces", "d_joins", "joins_share", "kept"}},
    "verification": {"tolerance", "kept", "not_kept", "fs_hz", "vehicle",
                     "duration_s"}

(``verified`` and ``verification`` are ``null`` without verification.) The
CLI adds ``"repair": {"rounds", "max_rounds", "p_selected"}`` when it selected
again with raised targets for loads the written road missed
(``replay.cli.equivalent``; ``verified[load].p`` stays the user's promise).
``from_m``/``to_m``: the rear wheel's span on the original track; ``at_m``:
where that piece starts on the short track.

Imports numpy, :mod:`onboard` (CRG reader) and :mod:`replay`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from replay.crg import read_crg
from replay.loads.model import LoadModel
from replay.opencrg import ridden_profile_m, write_crg
from replay.short_track import (
    DEFAULT_BLEND_M,
    DEFAULT_RUN_M,
    DEFAULT_TOLERANCE,
    ShortTrackError,
    TrackSource,
    layout_short_track,
    merge_segments,
    verify_short_track,
)

__all__ = ["write_short_track"]


def _sample_rate_hz(t_s: np.ndarray, name: str) -> float:
    dt = np.diff(np.asarray(t_s, np.float64))
    if dt.size == 0 or not np.all(dt > 0):
        raise ShortTrackError(f"track {name}: t_s must increase to give a sample rate")
    return float(1.0 / np.median(dt))


def write_short_track(path: str | Path, selected: Sequence[Mapping[str, str]],
                      rides: Mapping[str, Mapping[str, np.ndarray]],
                      roads: Mapping[str, str | Path], segment_m: float,
                      p: Mapping[str, float], model: LoadModel, *,
                      vehicle_name: str = "", run_m: float = DEFAULT_RUN_M,
                      join_m: float = DEFAULT_BLEND_M, join_accel_mps2: float | None = None,
                      verify: bool = True, tolerance: float = DEFAULT_TOLERANCE,
                      beta: float = 5.0) -> dict[str, Any]:
    """Write the selection as one OpenCRG road; verify it; return the JSON additions.

    ``rides``: the columns of every original track's loads CSV (``s_m``,
    ``t_s``, ``speed_mps`` and the loads named in ``p``), in the order the
    tracks were given; ``roads``: the CRG file of each track that has one
    (every selected track needs one).
    """
    used = list(dict.fromkeys(k["track"] for k in selected))
    missing = [name for name in used if name not in roads]
    if missing:
        raise ShortTrackError(f"-o needs the road of every selected track: give "
                              f"--track LOADS.csv@ROAD.crg for {missing}")
    with_speed = all("speed_mps" in rides[name] for name in used)
    if verify and not with_speed:
        raise ShortTrackError("verifying the short track needs the speeds of the original "
                              "rides (a speed_mps column in LOADS.csv); pass --no-verify to "
                              "write it without")
    sources: dict[str, TrackSource] = {}
    spacings, lengths = [], {}
    for name in used:
        road = read_crg(roads[name])
        _, z = ridden_profile_m(road, str(roads[name]))
        cols = rides[name]
        s = np.asarray(cols["s_m"], np.float64)
        # The rear wheel starts at the road's start: the ride's distance from there.
        ride_s = s - s[0]
        sources[name] = TrackSource(name, road.u_m - road.u_m[0], z, ride_s,
                                    np.asarray(cols["speed_mps"], np.float64)
                                    if with_speed else None,
                                    road_c_1pm=np.nan_to_num(road.curvature_1pm))
        spacings.append(road.du_m)
        lengths[name] = road.length_m
    ends = {name: float(np.asarray(rides[name]["s_m"])[-1] - np.asarray(rides[name]["s_m"])[0])
            for name in used}
    pieces = merge_segments(selected, segment_m, ends)
    ds = min(spacings)
    short = layout_short_track(pieces, sources, ds, model.vehicle.wheelbase_m, blend_m=join_m,
                               run_m=run_m, accel_mps2=join_accel_mps2)
    z = short.z_m
    accel = short.accel_mps2
    write_crg(path, nu=z.size, du_m=ds, v_m=np.array([-1.0, 1.0]),
              heading_rad=short.heading_rad,
              profile_m=lambda start, count: z[start:start + count],
              max_curvature_1pm=float(np.max(np.abs(short.curvature_1pm)))
              if short.curvature_1pm is not None else 0.0,
              comment=[f"motoprofile damage-equivalent track: {len(selected)} segments of "
                       f"{segment_m:g} m in {len(pieces)} pieces",
                       f"joins: one wheelbase, then a {join_m:g} m fade"
                       + (f", speed change <= {accel:.2f} m/s^2" if accel else ""),
                       f"one run-in and one run-out of {run_m:g} m (flat)",
                       "layout: 'motoprofile replay equivalent --json', written.layout"])
    written = read_crg(path)
    written_length = written.length_m
    original = sum(lengths.values()) if set(lengths) == set(rides) else float(
        sum(np.asarray(c["s_m"])[-1] - np.asarray(c["s_m"])[0] for c in rides.values()))
    piece_at = [sp.start_m for sp in short.spans if sp.kind == "piece"]
    doc: dict[str, Any] = {
        "written_length_m": written_length,
        "written": {
            "path": str(path), "length_m": written_length, "original_length_m": original,
            "length_share": written_length / original if original > 0 else None,
            "pieces": len(pieces), "segments": len(selected),
            "selected_m": short.span_length_m("piece"), "joins": max(len(pieces) - 1, 0),
            "joins_m": short.span_length_m("join"), "run_in_m": short.span_length_m("run-in"),
            "run_out_m": short.span_length_m("run-out"), "join_m": join_m,
            "join_accel_mps2": accel,
            "layout": [{"track": pc.track, "segments": [pc.segments[0], pc.segments[-1]],
                        "from_m": pc.start_m, "to_m": pc.end_m, "at_m": at}
                       for pc, at in zip(pieces, piece_at, strict=True)],
        },
        "verified": None,
        "verification": None,
    }
    if not verify:
        return doc
    _, z_written = ridden_profile_m(written, str(path))
    fs = _sample_rate_hz(rides[used[0]]["t_s"], used[0])
    # The road as written (float32 headings), cornered like the original rides.
    checks, cols = verify_short_track(short, z_written, model, list(rides.values()), p,
                                      fs_hz=fs, beta=beta, tolerance=tolerance,
                                      curvature_1pm=np.nan_to_num(written.curvature_1pm))
    doc["verified"] = {c.load: {"share": c.share, "d_short": c.d_short,
                                "d_original": c.d_original, "p": c.p, "d_pieces": c.d_pieces,
                                "d_joins": c.d_joins, "joins_share": c.joins_share,
                                "kept": c.kept} for c in checks}
    doc["verification"] = {
        "tolerance": tolerance, "kept": all(c.kept for c in checks),
        "not_kept": [c.load for c in checks if not c.kept],
        "fs_hz": float(1.0 / np.median(np.diff(cols["t_s"]))),
        "vehicle": vehicle_name or model.vehicle.name,
        "duration_s": float(cols["t_s"][-1]),
    }
    return doc
