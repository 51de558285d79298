"""Longitudinal damage-score matrices d_ij: a standard braking or acceleration per cell.

The thesis' outlook (Section 5.5) asks for matrices of acceleration and
braking manoeuvres of different magnitude. Axes (:mod:`onboard.histograms`):
longitudinal acceleration rows ``a_i`` = -1 g, -0.8 g, ..., 0, ..., +1 g
(``g = 9.81 m/s^2``, braking first) x speed bins ``v_j`` = 5 .. 60 m/s;
every cell is valid (a bike that cannot accelerate at 1 g at 60 m/s simply
never has a second there).

**The manoeuvre**, the longitudinal twin of the thesis' standard curve: on
a straight road of class ``road_class`` (default A), the acceleration goes
linearly from 0 to ``a_i`` in 1 s, is held 1 s and goes back to 0 in 1 s;
the speed is ``v_j`` in the middle of the held second (so it starts at
``v_j - a_i x 1 s`` and ends at ``v_j + a_i x 1 s``). Where that would stop
the bike (braking) or start it from below standstill (accelerating), the
three phases are shortened alike so that the speed at the slow end is 5 %
of ``v_j``: a hard stop at walking pace lasts less than a second. The
loads come from the load model's braking and acceleration
(:mod:`replay.loads.model`: ``F_x = m a``, braking ``brake_front_share`` to
the front, driving at the rear, load transfer by the sprung mass' inertia at
the CoG height): ``fx_front_n``, ``fx_rear_n`` and the vertical ones under
load transfer, ``fz_front_n_longitudinal``, ``fz_rear_n_longitudinal``,
``fs_front_n_longitudinal``, ``fs_rear_n_longitudinal``. The 0 g row is
steady riding at ``v_j`` and, like a vertical cell, takes the damage of
each 1 s window.

**What one count is.** One count ``n_ij`` of the longitudinal histogram is
a second (with a mean speed of at least 2.5 m/s) whose mean acceleration
from the speed signal (:mod:`onboard.longitudinal`) is nearest ``a_i`` and
whose mean speed is in bin ``v_j``. So ``d_ij`` is the manoeuvre's damage
(rainflow over the whole manoeuvre, repeated residue) divided by the
seconds the onboard unit counts as braking or accelerating for it
(``s_ij``: the seconds of the log's clock with a mean speed of at least 2.5
m/s that land outside the 0 g row, averaged over 20 positions of the
manoeuvre on the second clock; about 2 to 3 s, fewer for a hard stop at
walking pace). The edge seconds that overlap the manoeuvre only a little
land in the 0 g row and are credited as steady riding there. As
for the lateral matrices (:mod:`replay.loads.lateral`): a standard manoeuvre
counted as the onboard unit counts it carries its damage; a braking held
longer is credited per second; the ramp seconds land in the rows of their
own, lower, mean acceleration (and, since the speed changes, possibly in
the neighbouring speed bins).

Imports numpy, :mod:`onboard` and :mod:`replay.loads`.
"""

from __future__ import annotations

import numpy as np

from onboard.histograms import (
    LONGITUDINAL_ROWS_MPS2,
    SPEED_BINS_MPS,
    STANDSTILL_MPS,
    longitudinal_row_index,
)
from onboard.longitudinal import second_accelerations
from replay.loads.cell import (
    LONGITUDINAL_LOADS,
    CellResult,
    KindSpec,
    MatrixSettings,
    manoeuvre_cell,
    manoeuvre_road_m,
)
from replay.loads.model import LoadModel, simulate_loads

__all__ = ["CRUISE_ROW", "LONGITUDINAL_LOADS", "REFERENCE_CELL", "SPEC", "counted_seconds",
           "manoeuvre_seconds_by_row", "phase_s", "simulate_longitudinal_cell",
           "speed_profile"]

#: The row of steady riding (0 g).
CRUISE_ROW = LONGITUDINAL_ROWS_MPS2.index(0.0)
#: Reference of ``special_damage_ratio``: braking at 0.2 g at 10 m/s (a gentle stop).
REFERENCE_CELL: tuple[int, float] = (CRUISE_ROW - 1, 10.0)
#: Length of each of the three phases where the speed allows it (s).
PHASE_S = 1.0
#: Speed at the slow end of a shortened manoeuvre, as a share of ``v_j``.
SLOW_END_SHARE = 0.05
#: Positions of the manoeuvre on the log's second clock averaged in ``s_ij``.
PHASES = 20
VERSION = 1
_PROFILE_DT_S = 0.005
_COUNT_FS_HZ = 100
_RUN_OUT_S = 1.0


def phase_s(accel_mps2: float, speed_mps: float) -> float:
    """Length of each phase (s): 1 s, shorter where the speed change ``a x phase`` from
    the held second's middle to the slow end would leave less than 5 % of ``v_j``."""
    if accel_mps2 == 0.0:
        return PHASE_S
    return min(PHASE_S, (1.0 - SLOW_END_SHARE) * speed_mps / abs(accel_mps2))


def speed_profile(accel_mps2: float, speed_mps: float, lead_s: float, total_s: float,
                  dt_s: float = _PROFILE_DT_S) -> tuple[np.ndarray, np.ndarray, float]:
    """``(t_s, speed_mps, phase)``: the speed (m/s) every ``dt_s`` over ``total_s``, with the
    standard manoeuvre at ``accel_mps2`` (m/s^2) starting ``lead_s`` in, its held
    second's middle at ``speed_mps``; constant speed before and after."""
    tp = phase_s(accel_mps2, speed_mps)
    t = np.arange(round(total_s / dt_s) + 1) * dt_s
    x = t - lead_s
    a = accel_mps2 * np.interp(x, [0.0, tp, 2 * tp, 3 * tp], [0.0, 1.0, 1.0, 0.0],
                               left=0.0, right=0.0)
    # Integrated exactly for the trapezoid (piecewise linear a): trapezoid rule on a fine grid.
    v = np.concatenate([[0.0], np.cumsum(0.5 * (a[1:] + a[:-1]) * dt_s)])
    v_mid = np.interp(lead_s + 1.5 * tp, t, v)
    return t, np.maximum(v - v_mid + speed_mps, 0.0), tp


def manoeuvre_seconds_by_row(accel_mps2: float, speed_mps: float,
                             phases: int = PHASES) -> np.ndarray:
    """Seconds the onboard unit counts per longitudinal row (11) around one manoeuvre at
    ``accel_mps2`` (m/s^2) and ``speed_mps`` (m/s), averaged over ``phases`` positions
    on the second clock (2 s of steady riding plus a fraction before it, 3 s after)."""
    rows = np.zeros(len(LONGITUDINAL_ROWS_MPS2))
    per = _COUNT_FS_HZ
    for k in range(phases):
        lead = 2.0 + k / phases
        tp = phase_s(accel_mps2, speed_mps)
        _, v, _ = speed_profile(accel_mps2, speed_mps, lead, lead + 3 * tp + 3.0, 1.0 / per)
        accel = second_accelerations(v[:-1], per)
        n = accel.size
        mean_v = v[: n * per].reshape(n, per).mean(axis=1)
        ok = np.isfinite(accel) & (mean_v >= STANDSTILL_MPS)
        rows += np.bincount(longitudinal_row_index(accel[ok]), minlength=rows.size)
    return rows / phases


def counted_seconds(accel_mps2: float, speed_mps: float) -> float:
    """``s_ij``: seconds the onboard unit counts as braking or accelerating (outside the
    0 g row) for one manoeuvre (see the module docstring); 1 for the 0 g row, whose unit
    is a 1 s window."""
    if accel_mps2 == 0.0:
        return 1.0
    rows = manoeuvre_seconds_by_row(accel_mps2, speed_mps)
    return float(rows.sum() - rows[CRUISE_ROW])


def simulate_longitudinal_cell(model: LoadModel, row: int, speed_mps: float, seed: int,
                               settings: MatrixSettings) -> CellResult:
    """Ride one longitudinal cell's manoeuvre with one road seed: the damage of the whole
    manoeuvre (the 0 g row: of each 1 s window of 3 s) and the largest value from its
    start to the ride's end, per load."""
    a_i = LONGITUDINAL_ROWS_MPS2[row]
    lead = settings.run_in_s
    tp = phase_s(a_i, speed_mps)
    total = lead + 3 * tp + _RUN_OUT_S
    t, v, _ = speed_profile(a_i, speed_mps, lead, total)
    dist = float(np.sum(0.5 * (v[1:] + v[:-1]) * np.diff(t)))
    length = dist + model.vehicle.wheelbase_m + 1.0
    n = int(np.ceil(length / settings.ds_m)) + 1
    z = manoeuvre_road_m(settings, n, seed, row, speed_mps, salt=700_000)
    res = simulate_loads(model, np.arange(n) * settings.ds_m, z, t, v)
    ts = res.t_s
    window = (ts >= lead) & (ts < lead + 3 * tp)
    return manoeuvre_cell(res.columns, max(res.lift_off_s), res.fs_hz, LONGITUDINAL_LOADS,
                          window, ts >= lead, row, speed_mps, seed, settings,
                          per_second=row == CRUISE_ROW)


def _counted(model: LoadModel, row: int, speed_mps: float) -> float:
    return counted_seconds(LONGITUDINAL_ROWS_MPS2[row], speed_mps)


SPEC = KindSpec(
    kind="longitudinal", rows=LONGITUDINAL_ROWS_MPS2, row_unit="m/s^2",
    loads=LONGITUDINAL_LOADS,
    valid=np.ones((len(LONGITUDINAL_ROWS_MPS2), len(SPEED_BINS_MPS)), dtype=bool),
    reference_cell=REFERENCE_CELL, version=VERSION,
    manoeuvre="standard braking/acceleration 1 s to a_i, 1 s held, 1 s back",
    simulate=simulate_longitudinal_cell, counted_seconds=_counted)
