"""Wheel loads of a virtual track: a road file and a speed profile ridden by the load model.

:func:`simulate_track` is what ``replay simulate`` does, for any caller: read
the OpenCRG road and the speed-profile CSV, ride them with the built-in
reduced load model (:mod:`replay.loads.model`), write the loads table (CSV or
Parquet) and beside it the ride identity ``LOADS.ride.json``
(:mod:`replay.ride_file`). It returns a :class:`TrackLoads` that can say what
happened in one line (:meth:`TrackLoads.summary`) or as JSON.

Imports :mod:`onboard` (CSV and Parquet tables), :mod:`replay.crg`,
:mod:`replay.opencrg`, :mod:`replay.loads` and :mod:`replay.ride_file`;
numpy inside the functions.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

__all__ = ["TrackLoads", "simulate_track"]


@dataclass(frozen=True)
class TrackLoads:
    """A simulated ride of a track, written.

    Attributes
    ----------
    output:
        The loads table written.
    ride_file:
        Its ride identity (``motoprofile.simulated-ride/1``).
    columns:
        The table's columns (SI units as named: ``t_s``, ``fz_front_n``, ...).
    road_length_m, long_section_v_m:
        The road's length and the lateral position of the long section ridden, m.
    lift_off_s:
        Time the front and rear tyre are off the road, s.
    stopped_at_road_end:
        Whether the ride ended where the front wheel reached the road's end.
    not_ridden_m, not_ridden_s:
        The end of the speed profile that was not ridden then (m, s; 0 otherwise).
    """

    output: str
    ride_file: Path
    columns: dict[str, Any]
    road_length_m: float
    long_section_v_m: float
    lift_off_s: tuple[float, float]
    stopped_at_road_end: bool
    not_ridden_m: float
    not_ridden_s: float

    @property
    def duration_s(self) -> float:
        """Simulated time, s."""
        return float(self.columns["t_s"][-1])

    def summary(self) -> str:
        """One line: duration, road, peak tyre forces, lift-off, where it was written."""
        cols = self.columns
        note = ""
        if self.stopped_at_road_end:
            note = (f" (the speed profile's last {self.not_ridden_m:.1f} m "
                    f"({self.not_ridden_s:.2f} s) are not ridden: the front wheel starts a "
                    "wheelbase ahead of the rear and the ride ends where it reaches the "
                    "road's end)")
        return (f"{self.duration_s:.1f} s simulated on {self.road_length_m:.0f} m of road "
                f"(long section v = {self.long_section_v_m:.2f} m): max F_z front "
                f"{cols['fz_front_n'].max():.0f} N, rear {cols['fz_rear_n'].max():.0f} N; "
                f"front tyre off the road {self.lift_off_s[0]:.2f} s, rear "
                f"{self.lift_off_s[1]:.2f} s -> {self.output} (ride identity: "
                f"{self.ride_file.name}){note}")

    def to_json(self) -> dict[str, Any]:
        """The ride identity with the output's path, peak loads and lift-off."""
        cols = self.columns
        return {"output": self.output, "ride_file": str(self.ride_file),
                **json.loads(self.ride_file.read_text(encoding="utf-8")),
                "max_load_n": {k: float(cols[k].max()) for k in
                               ("fz_front_n", "fz_rear_n", "fs_front_n", "fs_rear_n")},
                "lift_off_s": {"front": self.lift_off_s[0], "rear": self.lift_off_s[1]},
                "not_ridden_m": self.not_ridden_m, "not_ridden_s": self.not_ridden_s}


def simulate_track(road_path: str | Path, speed_path: str | Path, output: str | Path, *,
                   vehicle: str | Path | None = None, fs_hz: float = 1000.0,
                   fmt: str | None = None) -> TrackLoads:
    """Ride the OpenCRG road ``road_path`` at the speed profile ``speed_path`` (CSV with
    ``t_s,s_m,speed_mps``) with the built-in load model of ``vehicle`` (a vehicle TOML;
    None: the shipped bike), sampled at ``fs_hz``, and write ``output`` (``fmt`` csv or
    parquet; None: parquet when it ends in ``.parquet``) and its ride identity beside it.

    The rear wheel starts at the road's start and the front wheel a wheelbase ahead;
    the ride ends with the speed profile or where the front wheel reaches the road's
    end (by the model's own integration of the speed, not the CSV's ``s_m``).
    """
    import numpy as np

    from onboard.csvio import read_csv_columns, write_csv_columns
    from replay.crg import read_crg
    from replay.loads import load_model, simulate_loads
    from replay.opencrg import ridden_profile_m
    from replay.ride_file import sha256_file, write_ride_file

    fmt = fmt or ("parquet" if str(output).lower().endswith(".parquet") else "csv")
    if fmt == "parquet":
        from onboard.tables import pyarrow_or_error

        pyarrow_or_error("--format parquet")
    road = read_crg(road_path)
    v_line, z = ridden_profile_m(road, str(road_path))
    curvature = np.nan_to_num(road.curvature_1pm)
    speed = read_csv_columns(speed_path, required=["t_s", "s_m", "speed_mps"],
                             only=["t_s", "s_m", "speed_mps"])
    model = load_model(vehicle)
    result = simulate_loads(model, road.u_m, z, speed["t_s"], speed["speed_mps"],
                            curvature_1pm=curvature, out_fs_hz=fs_hz, until_road_end=True)
    cols = dict(result.columns)
    cols["s_m"] = cols["s_m"] + float(speed["s_m"][0])
    if fmt == "parquet":
        from onboard.tables import write_parquet_columns

        write_parquet_columns(output, cols, {"schema": "motoprofile.loads/1",
                                             "fs_hz": f"{result.fs_hz:g}"})
    else:
        write_csv_columns(output, cols)
    ride_file = write_ride_file(
        output, cols,
        road={"file": str(road_path), "sha256": sha256_file(road_path),
              "length_m": road.length_m, "long_section_v_m": v_line,
              "comment": road.comment.strip().splitlines()[0] if road.comment.strip() else ""},
        speed_profile=speed_path,
        vehicle={"name": model.vehicle.name, "fingerprint": model.vehicle.fingerprint(),
                 "file": str(vehicle) if vehicle else None},
        fs_hz=result.fs_hz, stopped_at_road_end=result.stopped_at_road_end)
    duration = float(result.t_s[-1])
    rest_m = float(speed["s_m"][-1] - cols["s_m"][-1]) if result.stopped_at_road_end else 0.0
    rest_s = (float(speed["t_s"][-1] - speed["t_s"][0]) - duration
              if result.stopped_at_road_end else 0.0)
    return TrackLoads(output=str(output), ride_file=Path(ride_file), columns=cols,
                      road_length_m=road.length_m, long_section_v_m=v_line,
                      lift_off_s=(result.lift_off_s[0], result.lift_off_s[1]),
                      stopped_at_road_end=result.stopped_at_road_end,
                      not_ridden_m=max(rest_m, 0.0), not_ridden_s=max(rest_s, 0.0))
