"""A damage-equivalent short track from simulated tracks, start to end (thesis Chapter 3).

What ``replay equivalent`` does, for any caller: :func:`read_tracks` cuts
simulated tracks (``LOADS.csv`` of ``replay simulate``, each with its road)
into segments and counts their pseudo-damage; :func:`solve_equivalent`
selects the segments (:func:`replay.equivalent.select_equivalent`), writes
the selection as one OpenCRG road and verifies it (:mod:`replay.short_run`),
and selects again with raised targets while the verified share of a load
falls short (``repair`` rounds). The result is the ``replay equivalent
--json`` document (docs/architecture.md §5.1) with the selection beside it.

Imports the standard library, :mod:`onboard.csvio` and the replay modules it
drives (equivalent, loads, ride_file, short_run), inside the functions.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

__all__ = ["EquivalentOptions", "check_options", "check_speeds", "read_tracks",
           "solve_equivalent"]


@dataclass(frozen=True)
class EquivalentOptions:
    """How the selection is made and the short track written (the options of ``replay
    equivalent``, same defaults; lengths in m, accelerations in m/s^2, times in s).

    ``output`` None selects only; ``verify`` None verifies when ``output`` is given;
    ``objective`` None minimises the written length with ``output`` and the number of
    segments (the thesis' rule) without; ``vehicle`` None is the shipped bike.
    """

    segment_m: float | None = None
    beta: float = 5.0
    time_limit_s: float = 60.0
    output: str | None = None
    run_m: float = 10.0
    join_m: float = 5.0
    join_accel_mps2: float | None = None
    verify: bool | None = None
    tolerance: float = 0.05
    repair: int = 2
    vehicle: str | None = None
    objective: str | None = None


def check_options(opts: EquivalentOptions, damage_table: bool = False) -> None:
    """Refuse options that cannot work before the solver runs (``damage_table``: the
    damages come from a table, not from tracks with roads)."""
    from replay.equivalent import EquivalentTrackError

    if opts.verify and not opts.output:
        raise EquivalentTrackError("--verify rides the written short track: give -o SHORT.crg")
    if opts.output and damage_table:
        raise EquivalentTrackError("-o needs --track LOADS.csv@ROAD.crg: a --damage table has "
                                   "no roads to cut the segments from")
    if not (opts.run_m >= 0 and opts.join_m > 0 and 0 <= opts.tolerance < 1):
        raise EquivalentTrackError("--run-m must be >= 0, --join-m > 0 and --tolerance in "
                                   "[0, 1)")
    if opts.join_accel_mps2 is not None and not opts.join_accel_mps2 > 0:
        raise EquivalentTrackError("--join-accel-mps2 must be > 0 m/s^2")
    if opts.repair < 0:
        raise EquivalentTrackError("--repair must be >= 0 rounds")


def read_tracks(specs: list[str], segment_m: float | None, beta: float = 5.0
                ) -> tuple[Any, dict[str, Any], dict[str, str], dict[str, str]]:
    """The damage table of ``LOADS.csv[@ROAD.crg]`` tracks cut into ``segment_m``
    segments, and their columns, roads and file names by track name (the folder of
    ``LOADS.csv``, or its stem)."""
    from onboard.csvio import read_csv_columns
    from replay.equivalent import EquivalentTrackError, segment_damage

    if not segment_m:
        raise EquivalentTrackError("--track needs --segment-m (the thesis used 15 m)")
    rides: dict[str, dict[str, Any]] = {}
    roads: dict[str, str] = {}
    files: dict[str, str] = {}
    for spec in specs:
        loads, _, road = spec.partition("@")
        name = Path(loads).parent.name or Path(loads).stem
        if name in rides:
            name = f"{name}-{len(rides)}"
        rides[name] = read_csv_columns(loads, required=["s_m"])
        files[name] = loads
        if road:
            roads[name] = road
    table = segment_damage(list(rides.items()), segment_m, beta=beta)
    return table, rides, roads, files


def check_speeds(opts: EquivalentOptions, rides: dict[str, Any], files: dict[str, str]
                 ) -> None:
    """Refuse to verify a short track of rides without ``speed_mps`` (the verification
    rides it at the original speeds)."""
    from replay.equivalent import EquivalentTrackError

    no_speed = [f for name, f in files.items() if "speed_mps" not in rides[name]]
    if opts.output and opts.verify is not False and no_speed:
        raise EquivalentTrackError(
            f"{no_speed[0]} has no speed_mps column: the verification rides the short "
            "track at the original speeds; pass --no-verify to write it without")


def _raised(p_selected: dict[str, float], doc: dict[str, Any], tolerance: float
            ) -> dict[str, float] | None:
    """The selection's targets raised by each short load's shortfall, or None if none can rise.

    A load whose verified share fell short of its promise p gets its target
    raised by ``p - share`` plus half the tolerance (so the next road aims at
    the middle of the band, not its edge), capped at 1.
    """
    raised = dict(p_selected)
    for load in doc["verification"]["not_kept"]:
        v = doc["verified"][load]
        raised[load] = min(1.0, p_selected[load] + (v["p"] - v["share"]) + 0.5 * tolerance)
    return raised if raised != p_selected else None


def solve_equivalent(table: Any, promise: dict[str, float], opts: EquivalentOptions, *,
                     rides: dict[str, Any] | None = None, roads: dict[str, str] | None = None,
                     files: dict[str, str] | None = None) -> tuple[Any, dict[str, Any]]:
    """Select the damage-equivalent segments of ``table`` keeping ``promise[load]`` of
    each load's damage; with ``opts.output`` write, verify and repair the short track.

    Returns the last selection and the ``replay equivalent --json`` document.
    """
    from replay.equivalent import (
        EquivalentTrackError,
        count_pieces,
        segment_follows,
        select_equivalent,
        selection_table,
    )

    rides, roads, files = rides or {}, roads or {}, files or {}
    check_speeds(opts, rides, files)
    objective = opts.objective or ("written" if opts.output else "segments")
    model = None
    if opts.output or objective == "written":
        from replay.loads import load_model

        model = load_model(opts.vehicle)  # once: the joins' cost and the verification ride
    # What a join adds at the least: one wheelbase of the road after, then the fade.
    join_cost_m = (model.vehicle.wheelbase_m + opts.join_m
                   if model is not None and objective == "written" else 0.0)
    follows = segment_follows(table.keys)
    segment_m = opts.segment_m or 0.0
    if opts.output and not segment_m > 0:
        raise EquivalentTrackError("-o cuts the short track from --track rides: give "
                                   "--segment-m (the thesis used 15 m)")

    def select(p_selected: dict[str, float]) -> tuple[Any, dict[str, Any]]:
        sel = select_equivalent(table.damage, [p_selected[n] for n in table.loads],
                                time_limit_s=opts.time_limit_s, lengths_m=table.lengths_m,
                                follows=follows, join_m=join_cost_m)
        doc = selection_table(sel, table.keys, table.lengths_m)
        doc["objective"] = {"minimised": objective, "join_cost_m": join_cost_m,
                            "pieces": count_pieces(sel.selected, follows)}
        doc["p"] = promise
        doc["loads"] = {n: {"d_res": float(sel.d_res[i]), "d_tot": float(sel.d_tot[i]),
                            "share": float(sel.share[i])} for i, n in enumerate(table.loads)}
        if opts.output:
            doc["output"] = opts.output
            doc.update(_write_short(opts.output, segment_m, opts, model, doc, rides, roads,
                                    files))
        return sel, doc

    p_selected = dict(promise)
    sel, doc = select(p_selected)
    rounds = 0
    while (opts.output and doc.get("verification") and not doc["verification"]["kept"]
           and rounds < opts.repair
           and (raised := _raised(p_selected, doc, opts.tolerance)) is not None):
        rounds += 1
        p_selected = raised
        sel, doc = select(p_selected)
    if opts.output and doc.get("verification"):
        doc["repair"] = {"rounds": rounds, "max_rounds": opts.repair,
                         "p_selected": p_selected}
    return sel, doc


def _write_short(output: str, segment_m: float, opts: EquivalentOptions, model: Any,
                 doc: dict[str, Any],
                 rides: dict[str, Any], roads: dict[str, str], files: dict[str, str]
                 ) -> dict[str, Any]:
    from replay.ride_file import check_simulated_vehicle
    from replay.short_run import write_short_track

    if opts.verify is not False:
        for loads in files.values():
            check_simulated_vehicle(loads, model.vehicle.fingerprint(),
                                    "verify with the same vehicle (or --no-verify):")
    return write_short_track(
        output, doc["selected"], rides, roads, segment_m, doc["p"], model,
        vehicle_name=opts.vehicle or model.vehicle.name, run_m=opts.run_m,
        join_m=opts.join_m, join_accel_mps2=opts.join_accel_mps2,
        verify=opts.verify is not False, tolerance=opts.tolerance, beta=opts.beta)
