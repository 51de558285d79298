"""``replay track``: every file of a virtual track, written all at once or not at all.

For a :class:`replay.track.Track`, riders and road seeds (thesis Section
4.3.3: N road seeds x riders give the scatter) this writes::

    DIR/seed-<k>/road.crg          OpenCRG road of seed k (streamed)
    DIR/seed-<k>/road.xodr         OpenDRIVE plan view, linking road.crg
    DIR/seed-<k>/speed-<rider>.csv speed profile of each rider (10 Hz)
    DIR/seed-<k>/road.png          elevation and PSD against the ISO classes
    DIR/trajectory.png, DIR/speed-<rider>.png   trajectory; speed and gg diagram
    DIR/summary.json               motoprofile.replay-summary/1

The speed profile and the plan view do not depend on the road seed (the
seed only draws the phases of the vertical profile), so they are computed
once and hard-linked into every seed directory (copied where the file
system has no hard links). Everything is written into a hidden sibling
directory and renamed to ``DIR`` at the end; on any error (or Ctrl-C) that
directory is removed, so ``DIR`` is either complete or untouched. An
existing non-empty ``DIR`` is refused unless ``force`` (then it is replaced
only after the new one is complete).

Seeds can run in worker processes (``jobs``); each streams its CRG file in
blocks, so memory stays bounded by the block size (plus, for the ``fft``
road method, the unit road).

``summary.json`` (``motoprofile.replay-summary/1``)::

    {"schema", "source", "track": {"length_m", "class_distance_m", "curves",
     "curve_issues": [...], "warnings": [...], "filled_m"},
     "road": {settings}, "riders": [{rider}],
     "runs": [{"rider", "seed", "duration_s", "distance_m", "max_speed_mps",
               "mean_speed_mps", "max_accel_mps2", "max_decel_mps2",
               "max_lat_accel_mps2", "max_friction_use", "files"}],
     "seeds": [{"seed", "rms_m", "road_class", "gd_n0_m3", "psd_length_m",
                "files"}],
     "spread": {"duration_s": {rider: {"min", "median", "max"}},
                "rms_m": {...}, "gd_n0_m3": {...}}}

Imports numpy, :mod:`onboard` and :mod:`replay` modules.
"""

from __future__ import annotations

import concurrent.futures
import json
import math
import os
import shutil
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from onboard.iso8608 import CLASSES
from onboard.profile import classify_profile, profile_psd
from replay.errors import OutputError
from replay.opencrg import CRG_ROW_BLOCK, write_crg
from replay.opendrive import write_opendrive
from replay.riders import Rider, rider_to_json
from replay.road import RoadGenerator, RoadSettings, lateral_positions_m
from replay.speed import DEFAULT_SPEED_DS_M, SpeedProfile, TimeSeries, resample, speed_profile
from replay.speed_csv import format_speed_csv
from replay.track import Track

__all__ = ["DEFAULT_RIDERS", "SUMMARY_SCHEMA", "TrackOptions", "check_output_dir",
           "track_report", "write_track"]

#: The riders of a track when nobody names one: all of thesis Table 4.5.
DEFAULT_RIDERS = ("beginner", "advanced", "expert")

SUMMARY_SCHEMA = "motoprofile.replay-summary/1"
#: Samples of each seed's road used for its PSD and class estimate (100 km at 5 cm).
_PSD_SAMPLES = 1 << 21

Progress = Callable[[float, str], None]


@dataclass(frozen=True)
class TrackOptions:
    """Settings of ``replay track`` other than the riders and seeds.

    ``width_m``: road width (default 3 m); ``lateral_lines``: long sections
    across it in the CRG (default 2, at the road's edges: the profile is the
    same across, so more lines only make the file larger);
    ``speed_ds_m``: distance grid of the speed profile (1 m); ``fs_hz``: rate
    of the speed CSV (10 Hz); ``plots``; ``jobs``: worker processes for the
    seeds (1 = in this process).
    """

    road: RoadSettings = field(default_factory=RoadSettings)
    width_m: float = 3.0
    lateral_lines: int = 2
    speed_ds_m: float = DEFAULT_SPEED_DS_M
    fs_hz: float = 10.0
    plots: bool = True
    jobs: int = 1


def check_output_dir(out_dir: Path, force: bool) -> None:
    """Refuse an existing non-empty output directory unless ``force``."""
    if out_dir.exists() and not out_dir.is_dir():
        raise OutputError(f"{out_dir} exists and is not a directory: choose another -o")
    if out_dir.is_dir() and any(out_dir.iterdir()) and not force:
        raise OutputError(f"{out_dir} exists and is not empty: choose another -o, or pass "
                          "--force to replace it")


def _link(src: Path, dst: Path) -> None:
    try:
        os.link(src, dst)
    except OSError:
        shutil.copyfile(src, dst)


def _stats(values: np.ndarray) -> dict[str, float]:
    return {"min": float(np.min(values)), "median": float(np.median(values)),
            "max": float(np.max(values))}


def _run_stats(profile: SpeedProfile, series: TimeSeries) -> dict[str, float]:
    a = profile.accel_lon_mps2
    return {
        "duration_s": profile.duration_s,
        "distance_m": float(profile.s_m[-1]),
        "max_speed_mps": float(profile.speed_mps.max()),
        "mean_speed_mps": float(profile.s_m[-1] / profile.duration_s),
        "max_accel_mps2": float(max(a.max(), 0.0)),
        "max_decel_mps2": float(max(-a.min(), 0.0)),
        "max_lat_accel_mps2": float(np.abs(series.accel_lat_mps2).max()),
        "max_friction_use": float(profile.friction_use().max()),
    }


def _seed_job(track: Track, options: TrackOptions, seed: int, seed_dir: str
              ) -> dict[str, Any]:
    """Write one seed's road.crg (and road.png); return its statistics."""
    out = Path(seed_dir)
    gen = RoadGenerator(track.layout, options.road, seed)
    v = lateral_positions_m(options.width_m, options.lateral_lines)
    head: list[np.ndarray] = []
    sums = [0.0, 0]

    def profile_m(start: int, count: int) -> np.ndarray:
        z = gen.chunk(start, count)
        sums[0] += float(np.sum(z * z))  # not np.dot: BLAS threads would fight the workers
        sums[1] += z.size
        kept = sum(h.size for h in head)
        if kept < _PSD_SAMPLES:
            head.append(z[: _PSD_SAMPLES - kept].copy())
        return z

    curv = max((abs(c.curvature_1pm) for c in track.trajectory.curves), default=0.0)
    write_crg(out / "road.crg", nu=gen.n_points, du_m=gen.ds_m, v_m=v,
              heading_rad=track.trajectory.heading_on_grid_rad, profile_m=profile_m,
              max_curvature_1pm=curv, block=CRG_ROW_BLOCK,
              comment=[f"motoprofile virtual track of {track.vehicle_id}",
                       f"road seed {seed}, {options.road.method}, "
                       f"{options.road.n_min_cpm}-{options.road.n_max_cpm} cycles/m",
                       f"{options.road.amplitude} amplitude, blend {options.road.blend_m} m"])
    z = np.concatenate(head)
    res = classify_profile(z, gen.ds_m)
    files = ["road.crg"]
    if options.plots:
        from replay.plots import plot_road

        n_cpm, psd = profile_psd(z, gen.ds_m)
        show = min(z.size, round(200.0 / gen.ds_m))
        plot_road(out / "road.png", np.arange(show) * gen.ds_m, z[:show], n_cpm, psd,
                  title=f"seed {seed}: first {show * gen.ds_m:.0f} m")
        files.append("road.png")
    return {"seed": seed, "rms_m": math.sqrt(sums[0] / max(sums[1], 1)),
            "road_class": res.road_class, "gd_n0_m3": res.gd_n0_m3,
            "psd_length_m": z.size * gen.ds_m, "files": files}


def _issue_json(track: Track) -> list[dict[str, Any]]:
    return [asdict(i) for i in track.curve_issues]


def write_track(track: Track, riders: Sequence[Rider], seeds: Sequence[int], out_dir: Path,
                options: TrackOptions | None = None, *, force: bool = False,
                source: dict[str, Any] | None = None,
                progress: Progress | None = None) -> dict[str, Any]:
    """Write every file of the track (see the module docstring); return the summary."""
    opts = options or TrackOptions()
    out_dir = Path(out_dir)
    names = [r.name for r in riders]
    if not riders or len(set(names)) != len(names):
        raise OutputError(f"give at least one rider, each once (got {names})")
    if not seeds or len(set(seeds)) != len(seeds):
        raise OutputError(f"give at least one road seed, each once (got {list(seeds)})")
    check_output_dir(out_dir, force)
    if opts.plots:
        from replay.plots import require_matplotlib

        require_matplotlib()
    report = progress or (lambda fraction, text: None)
    out_dir.parent.mkdir(parents=True, exist_ok=True)
    tmp = out_dir.parent / f".{out_dir.name}.partial-{os.getpid()}"
    if tmp.exists():
        shutil.rmtree(tmp)
    tmp.mkdir()
    steps = len(riders) + len(seeds) + 1
    done = 0
    try:
        seed_dirs = [tmp / f"seed-{k}" for k in seeds]
        for d in seed_dirs:
            d.mkdir()
        first = seed_dirs[0]
        crg_length = (RoadGenerator(track.layout, opts.road).n_points - 1) * opts.road.ds_m
        write_opendrive(first / "road.xodr", track.trajectory, width_m=opts.width_m,
                        name=f"motoprofile track of {track.vehicle_id}", crg_file="road.crg",
                        crg_length_m=crg_length)
        if opts.plots:
            from replay.plots import plot_trajectory

            plot_trajectory(tmp / "trajectory.png", track.trajectory,
                            title=f"{track.vehicle_id}: {track.length_m / 1000:.1f} km")
        runs_by_rider: dict[str, dict[str, float]] = {}
        for rider in riders:
            report(done / steps, f"speed profile of {rider.name}")
            prof = speed_profile(track.layout, track.trajectory, rider, opts.speed_ds_m)
            series = resample(prof, track.trajectory, track.layout, opts.fs_hz)
            (first / f"speed-{rider.name}.csv").write_bytes(format_speed_csv(series))
            runs_by_rider[rider.name] = _run_stats(prof, series)
            if opts.plots:
                from replay.plots import plot_speed

                plot_speed(tmp / f"speed-{rider.name}.png", prof, series)
            done += 1
        shared = ["road.xodr"] + [f"speed-{r.name}.csv" for r in riders]
        for d in seed_dirs[1:]:
            for name in shared:
                _link(first / name, d / name)
        seed_stats: list[dict[str, Any]] = []
        report(done / steps, f"road seeds 0/{len(seeds)}")
        if opts.jobs > 1 and len(seeds) > 1:
            with concurrent.futures.ProcessPoolExecutor(max_workers=opts.jobs) as pool:
                futures = [pool.submit(_seed_job, track, opts, k, str(d))
                           for k, d in zip(seeds, seed_dirs, strict=True)]
                for fut in concurrent.futures.as_completed(futures):
                    seed_stats.append(fut.result())
                    done += 1
                    report(done / steps, f"road seeds {len(seed_stats)}/{len(seeds)}")
        else:
            for k, d in zip(seeds, seed_dirs, strict=True):
                seed_stats.append(_seed_job(track, opts, k, str(d)))
                done += 1
                report(done / steps, f"road seeds {len(seed_stats)}/{len(seeds)}")
        seed_stats.sort(key=lambda x: x["seed"])
        for s in seed_stats:
            s["files"] = sorted(s["files"] + shared)
        summary = _summary(track, riders, seeds, opts, runs_by_rider, seed_stats, source)
        (tmp / "summary.json").write_text(json.dumps(summary, indent=2, allow_nan=False) + "\n",
                                          encoding="utf-8")
        _replace(tmp, out_dir)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    report(1.0, "done")
    return summary


def _replace(tmp: Path, out_dir: Path) -> None:
    old = None
    if out_dir.exists():
        old = out_dir.parent / f".{out_dir.name}.old-{os.getpid()}"
        out_dir.rename(old)
    tmp.rename(out_dir)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


def _finite(x: float | None) -> float | None:
    return None if x is None or not math.isfinite(x) else float(x)


def _summary(track: Track, riders: Sequence[Rider], seeds: Sequence[int], opts: TrackOptions,
             runs_by_rider: dict[str, dict[str, float]], seed_stats: list[dict[str, Any]],
             source: dict[str, Any] | None) -> dict[str, Any]:
    runs = []
    for rider in riders:
        for s in seed_stats:
            runs.append({"rider": rider.name, "seed": s["seed"], **runs_by_rider[rider.name],
                         "files": {"crg": f"seed-{s['seed']}/road.crg",
                                   "xodr": f"seed-{s['seed']}/road.xodr",
                                   "speed_csv": f"seed-{s['seed']}/speed-{rider.name}.csv"}})
    gd = [s["gd_n0_m3"] for s in seed_stats if _finite(s["gd_n0_m3"]) is not None]
    for s in seed_stats:
        s["gd_n0_m3"] = _finite(s["gd_n0_m3"])
    return {
        "schema": SUMMARY_SCHEMA,
        "source": source or {},
        "track": {
            "vehicle_id": track.vehicle_id,
            "length_m": track.length_m,
            "class_distance_m": track.class_distance_m(),
            "curves": len(track.trajectory.curves),
            "curve_issues": _issue_json(track),
            "warnings": list(track.warnings),
            "filled_m": track.filled_m,
        },
        "road": {**asdict(opts.road), "width_m": opts.width_m,
                 "lateral_lines": opts.lateral_lines, "classes": list(CLASSES)},
        "speed": {"ds_m": opts.speed_ds_m, "fs_hz": opts.fs_hz},
        "riders": [rider_to_json(r) for r in riders],
        "seeds": seed_stats,
        "runs": runs,
        "spread": {
            "duration_s": {r.name: _stats(np.array([runs_by_rider[r.name]["duration_s"]]
                                                   * len(seeds))) for r in riders},
            "rms_m": _stats(np.array([s["rms_m"] for s in seed_stats])),
            "gd_n0_m3": _stats(np.array(gd)) if gd else None,
        },
    }


def track_report(track: Track, riders: Sequence[Rider], summary: dict[str, Any],
                 out_dir: Path) -> list[str]:
    """What ``replay track`` prints of a written track: length, curves, seeds x riders,
    each rider's duration and largest accelerations (m/s^2), the road's rms over seeds."""
    seeds = summary["seeds"]
    lines = [f"{track.vehicle_id}: {track.length_m / 1000:.2f} km, "
             f"{len(track.trajectory.curves)} curves, {len(seeds)} seeds x {len(riders)} "
             f"riders -> {out_dir}",
             f"{'rider':<12}{'duration s':>12}{'max accel':>11}{'max brake':>11}"
             f"{'max lat':>9}  (m/s^2)"]
    for r in riders:
        run0 = next(x for x in summary["runs"] if x["rider"] == r.name)
        lines.append(f"{r.name:<12}{run0['duration_s']:>12.1f}{run0['max_accel_mps2']:>11.2f}"
                     f"{run0['max_decel_mps2']:>11.2f}{run0['max_lat_accel_mps2']:>9.2f}")
    spread = summary["spread"]["rms_m"]
    lines.append(f"road rms over seeds: {1000 * spread['min']:.2f} .. "
                 f"{1000 * spread['max']:.2f} mm")
    lines.append(f"summary: {out_dir / 'summary.json'}")
    return lines
