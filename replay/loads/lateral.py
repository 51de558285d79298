"""Lateral damage-score matrices d_ij: the thesis' standard curve in every cell (Section 5.4).

Axes (thesis Table 5.2, :mod:`onboard.histograms`): curvature rows
``c_i = g / v_i^2`` (0.3924 ... 0.0027 1/m) x speed bins ``v_j`` = 5 .. 60
m/s; a cell is in ``J(i)`` (Eq. 5.6) where ``v_j^2 c_i <= 1 g``, the 78
cells on and below the diagonal. Every other cell must be null.

**The manoeuvre.** In cell (i, j) the bike rides at constant ``v_j`` the
thesis' standard curve: 1 s from the straight to ``c_i`` (curvature linear
in distance, a clothoid), 1 s held, 1 s back, after a run-in on the straight
and followed by a short run-out, on a road of ISO 8608 class
``road_class`` (default A: a good road; the roughness of the road a customer
rides is what the vertical matrices count) for several road seeds. The
cornering model is :mod:`replay.loads.cornering` (quasi-steady lean, the
half-vehicle in the load plane, roughness acting on in the curve). Loads:
``fy_front_n``, ``fy_rear_n`` and the vertical ones in the curve,
``fz_front_n_lateral``, ``fz_rear_n_lateral``, ``fs_front_n_lateral``,
``fs_rear_n_lateral`` (named apart from the vertical matrices' loads, as the
fleet keeps one kind per load name).

**What one count is, and d_ij of the same unit.** One count ``n_ij`` of the
lateral histogram is one *second*: a whole second of the log's clock that
holds at least one sample inside a curve the onboard detector found
(|lean| from the 6 deg exit threshold, the curve reaching 10 deg and lasting
2 s, :mod:`onboard.curves`), in the row nearest the mean ``|c|`` of that
second's in-curve samples and the speed bin of its mean speed
(:mod:`onboard.histograms`). So ``d_ij`` is the damage of one such second:
the pseudo-damage of the whole standard curve (rainflow over its 3 s,
``sum L^beta`` on amplitudes, repeated residue) divided by the number of
seconds the onboard unit counts for it, ``s_ij``. ``s_ij`` is measured by
running the onboard curve detector on the manoeuvre's lean and speed, at 20
positions of the curve on the second clock (curves do not start on the
second), about 3.75 s at 1 g and 3.15 s at 0.25 g: ``s_ij d_ij`` is the
damage of the whole standard curve. Where the detector does not count the
curve at all (too little lean: below about 0.2 g), ``s_ij`` is the
manoeuvre's 3 s. ``tests/replay/loads/test_lateral.py`` rides twelve
standard curves through the onboard pipeline and finds ``s_ij`` seconds
counted per curve.

What this unit cannot know, stated so that nobody reads more into a
lateral score: a curve's damage is mostly one load cycle (0 -> F_y -> 0 on
entry and exit) plus the roughness in it, while the histogram counts
seconds, and only about a third of a standard curve's counted seconds land
in its own row: its entry and exit seconds, whose mean curvature is lower,
land in lower-curvature rows and are credited with those rows' (much
smaller, F^beta) d. So the score of one standard curve is 0.33 to 0.59 of
its damage (measured for the shipped bike on a smooth road; 0.59 at 1 g and
5 m/s, 0.33 at 1 g and 30 m/s): lateral scores rank customers, they are not
an absolute damage. (Solving per column for d so that every standard curve
scores exactly its damage is possible, the count matrix is triangular, but
it imprints the detector's speed-dependent counting on the matrix: its 1 g
diagonal then spreads by a factor of 3.) A curve held longer than the
standard curve is credited per second held.

**Plausibility** (thesis Table 5.3 was not): on a smooth road every row and
every column rises and the cells of equal lateral acceleration agree to a
per cent (the manoeuvre is the same load cycle at every speed); on a rough
road the diagonal rises with speed, because the road's roughness, which
rises with speed as in the vertical matrices, acts on the lateral force
(``F_y = F_z a_y / g`` at each wheel). ``tests/replay/loads/test_lateral.py``
measures both.

Service, special and misuse as for the vertical matrices (:mod:`replay.loads.matrix`).

Imports numpy, :mod:`onboard` and :mod:`replay.loads`.
"""

from __future__ import annotations

import numpy as np

from onboard.curves import CurveDetector, CurveDetectorConfig
from onboard.histograms import LATERAL_ROWS_1PM, SPEED_BINS_MPS, lateral_row_index
from onboard.histograms import lateral_valid_cells as _valid_cells
from onboard.pipeline import curve_config_for
from onboard.vehicle import Vehicle
from replay.loads.cell import (
    LATERAL_LOADS,
    CellResult,
    KindSpec,
    MatrixSettings,
    manoeuvre_cell,
    manoeuvre_road_m,
)
from replay.loads.cornering import cornering_state
from replay.loads.model import LoadModel, simulate_loads

__all__ = ["LATERAL_LOADS", "MANOEUVRE_S", "PHASES", "REFERENCE_CELL", "SPEC", "counted_seconds",
           "curvature_profile", "manoeuvre_seconds_by_row", "simulate_lateral_cell"]

#: The standard curve: into the curvature, held, out again (thesis Section 5.4), s each.
MANOEUVRE_S: tuple[float, float, float] = (1.0, 1.0, 1.0)
#: Positions of the curve on the log's second clock averaged in ``s_ij``.
PHASES = 20
#: Thesis Table 5.3 is normalised to 10 m/s and 0.0032 1/m: row 10, the reference
#: of ``special_damage_ratio``.
REFERENCE_CELL: tuple[int, float] = (10, 10.0)
_COUNT_FS_HZ = 100
_RUN_OUT_S = 1.0
#: Version of the lateral cell's simulation, part of its cache key.
VERSION = 1


def curvature_profile(s_m: np.ndarray, start_m: float, speed_mps: float,
                      curvature_1pm: float) -> np.ndarray:
    """The standard curve's curvature (1/m) on the road grid ``s_m`` (m): 0 before
    ``start_m``, linear up to ``curvature_1pm`` over ``v x 1 s``, held ``v x 1 s``,
    linear back over ``v x 1 s``, 0 after (a symmetric clothoid trapezoid)."""
    t_in, t_hold, t_out = MANOEUVRE_S
    knots = start_m + speed_mps * np.cumsum([0.0, t_in, t_hold, t_out])
    return np.interp(s_m, knots, [0.0, curvature_1pm, curvature_1pm, 0.0], left=0.0,
                     right=0.0)


def _lean_of_manoeuvre(curvature_1pm: float, speed_mps: float, vehicle: Vehicle,
                       lead_s: float) -> np.ndarray:
    """The rider's lean (rad) at :data:`_COUNT_FS_HZ` through the standard curve, which
    starts ``lead_s`` after the first sample, with straights around it."""
    total = lead_s + sum(MANOEUVRE_S) + 3.0
    t = np.arange(round(total * _COUNT_FS_HZ)) / _COUNT_FS_HZ
    c = curvature_profile(speed_mps * t, speed_mps * lead_s, speed_mps, curvature_1pm)
    return cornering_state(np.full(t.size, speed_mps), c,
                           tyre_crown_radius_m=vehicle.tyre_crown_radius_m,
                           cog_height_m=vehicle.cog_height_m).lean_rad


def manoeuvre_seconds_by_row(curvature_1pm: float, speed_mps: float, vehicle: Vehicle,
                             config: CurveDetectorConfig, phases: int = PHASES) -> np.ndarray:
    """Seconds the onboard unit counts per lateral row (12) for one standard curve at
    ``curvature_1pm`` (1/m) and ``speed_mps`` (m/s), averaged over ``phases`` positions
    of the curve on the second clock (2 s of straight plus a fraction before it)."""
    rows = np.zeros(len(LATERAL_ROWS_1PM))
    for k in range(phases):
        lean = _lean_of_manoeuvre(curvature_1pm, speed_mps, vehicle, 2.0 + k / phases)
        det = CurveDetector(_COUNT_FS_HZ, 0.0, config)
        a = det.push(np.full(lean.size, speed_mps), lean)
        b = det.finish()
        mean_c = np.concatenate([a.mean_abs_curvature_1pm, b.mean_abs_curvature_1pm])
        idx = lateral_row_index(mean_c[np.isfinite(mean_c)])
        rows += np.bincount(idx, minlength=rows.size)
    return rows / phases


def counted_seconds(curvature_1pm: float, speed_mps: float, vehicle: Vehicle,
                    config: CurveDetectorConfig) -> float:
    """``s_ij``: seconds the onboard unit counts for one standard curve (see the module
    docstring), or the manoeuvre's 3 s where it counts none."""
    s = float(manoeuvre_seconds_by_row(curvature_1pm, speed_mps, vehicle, config).sum())
    return s if s > 0 else float(sum(MANOEUVRE_S))


def manoeuvre_road(model: LoadModel, row: int, speed_mps: float, seed: int,
                   settings: MatrixSettings) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """The road (``s``, ``z`` in m), the curvature on it (1/m) and the ride's duration (s)
    of one lateral cell and seed: ``run_in_s`` of straight, the standard curve, 1 s on."""
    duration = settings.run_in_s + sum(MANOEUVRE_S) + _RUN_OUT_S
    length = speed_mps * duration + model.vehicle.wheelbase_m + 1.0
    n = int(np.ceil(length / settings.ds_m)) + 1
    s = np.arange(n) * settings.ds_m
    z = manoeuvre_road_m(settings, n, seed, row, speed_mps, salt=500_000)
    start = speed_mps * settings.run_in_s + model.vehicle.cog_to_rear_m  # the CoG enters it
    c = curvature_profile(s, start, speed_mps, LATERAL_ROWS_1PM[row])
    return s, z, c, duration


def simulate_lateral_cell(model: LoadModel, row: int, speed_mps: float, seed: int,
                          settings: MatrixSettings) -> CellResult:
    """Ride one lateral cell's standard curve with one road seed: the damage of the whole
    curve (its 3 s) and the largest value from its start to the ride's end, per load."""
    s, z, c, duration = manoeuvre_road(model, row, speed_mps, seed, settings)
    res = simulate_loads(model, s, z, np.array([0.0, duration]),
                         np.array([speed_mps, speed_mps]), curvature_1pm=c)
    t = res.t_s
    curve = (t >= settings.run_in_s) & (t < settings.run_in_s + sum(MANOEUVRE_S))
    return manoeuvre_cell(res.columns, max(res.lift_off_s), res.fs_hz, LATERAL_LOADS, curve,
                          t >= settings.run_in_s, row, speed_mps, seed, settings)


def _counted(model: LoadModel, row: int, speed_mps: float) -> float:
    return counted_seconds(LATERAL_ROWS_1PM[row], speed_mps, model.vehicle,
                           curve_config_for(model.vehicle))


SPEC = KindSpec(
    kind="lateral", rows=LATERAL_ROWS_1PM, row_unit="1/m", loads=LATERAL_LOADS,
    valid=_valid_cells(), reference_cell=REFERENCE_CELL, version=VERSION,
    manoeuvre="standard curve 1 s in, 1 s held, 1 s out", simulate=simulate_lateral_cell,
    counted_seconds=_counted)
assert SPEC.valid.sum() == 78 and len(SPEED_BINS_MPS) == 12  # Table 5.2: J(i) = I - (i - 1)
