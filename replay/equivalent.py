"""Damage-equivalent tracks: the fewest segments that keep p of every load's damage.

Thesis Section 3.2.3 (Eq. 3.4-3.13). Tracks ``l = 1..L`` are cut into
``M(l)`` segments; ``d[h, n]`` is the pseudo-damage of load ``n`` on segment
``h`` (the substitute index of Eq. 3.5 runs over all segments of all tracks).
A selection ``x`` (``x_h`` in {0, 1}) is feasible when every load keeps its
share, ``sum_h x_h d[h, n] >= p(n) d_tot(n)`` (Eq. 3.10-3.12). Among feasible
selections the thesis picks, in order: (1) the fewest segments, (2) the
highest ``d_comp = sum_n d_res(n)`` (Eq. 3.13).

The thesis enumerates combinations, which is exponential. Here the same
choice is made exactly by one mixed-integer program solved with HiGHS
(``scipy.optimize.milp``, ``mip_rel_gap = 0``)::

    min  sum_h x_h (1 - c_h / (2 C))     c_h = sum_n d[h, n],  C = sum_h c_h
    s.t. sum_h x_h d[h, n] / d_tot(n) >= p(n)   for every load n

The tie-break bonus of all segments together is 1/2, less than one segment,
so the optimum has the fewest segments and, among those, the highest
``d_comp``: the lexicographic order of the thesis. This is the two-stage
program (first the minimum count, then the maximum ``d_comp`` at that count)
in one solve; on 1,000 x 10 instances it gave the same selections in half
the time or less. Each load's constraint is divided by its total (columns
normalised, so every row reads "share >= p(n)" whatever the unit of the
load). The solver's answer is re-checked in float64 against the raw
damages; if a share misses p by the solver's tolerance, that right-hand
side is raised by the miss and the program solved again, so the result is
always feasible as the thesis defines it. ``optimal`` says whether the
solution was proven optimal within the time limit (otherwise the best
selection found and the gap are reported).

The written road (``replay equivalent -o``) is not the segments alone:
every piece after the first (a run of neighbouring segments) costs a join.
With ``join_m > 0`` the program minimises that written length instead of
the count (a departure from the thesis, which simulated each segment alone,
Fig. 3.12, so only the count mattered)::

    min  sum_h L_h x_h + join_m sum_h y_h  -  eps sum_h x_h c_h / C
    s.t. the shares as above,  y_h >= x_h - x_(h-1)  (x_(h-1) = 0 where h
         starts a track),  0 <= y_h <= 1

``y_h`` is 1 where a piece starts; the constant first piece does not
change the optimum. ``eps`` is a twentieth of the shortest segment or
join, so ``d_comp`` still breaks ties. On the demo's off-road track (516
segments of 15 m) this keeps the selected length within 1 % and halves the
pieces (51 -> 26), so the written road is 2-3 % shorter.

Imports numpy, scipy, :mod:`onboard.fileio` and :mod:`replay.errors`.
"""

from __future__ import annotations

import csv
import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from scipy.optimize import Bounds, LinearConstraint, milp
from scipy.sparse import csc_array, diags, hstack, identity

from onboard.fileio import FileErrors, read_text
from replay.errors import EquivalentTrackError

__all__ = [
    "DamageTable",
    "EquivalentSelection",
    "EquivalentTrackError",
    "count_pieces",
    "read_damage_table",
    "segment_damage",
    "segment_follows",
    "select_equivalent",
    "selection_table",
    "shortened_profile",
]

#: Load columns of a loads CSV that can be segmented.
LOAD_COLUMNS = ("fz_front_n", "fz_rear_n", "fx_front_n", "fx_rear_n", "fs_front_n",
                "fs_rear_n")

_MAX_REPAIRS = 5


@dataclass(frozen=True)
class EquivalentSelection:
    """The chosen segments and what they keep.

    Attributes
    ----------
    selected:
        Indices ``h`` of the chosen segments, ascending.
    d_res:
        Damage kept per load, shape (N,), in the loads' own units.
    d_tot:
        Total damage per load, shape (N,).
    share:
        ``d_res / d_tot`` per load.
    d_comp:
        ``sum_n d_res(n)`` (Eq. 3.13).
    optimal:
        Proven optimal (``mip_rel_gap = 0``) within the time limit.
    gap:
        Relative gap of the objective to the solver's bound when not proven
        optimal (0 when optimal, NaN when the solver gave no bound).
    solve_s:
        Solver wall time in s.
    """

    selected: tuple[int, ...]
    d_res: np.ndarray
    d_tot: np.ndarray
    share: np.ndarray
    d_comp: float
    optimal: bool
    gap: float
    solve_s: float

    @property
    def segments(self) -> int:
        """Number of chosen segments."""
        return len(self.selected)


@dataclass(frozen=True)
class DamageTable:
    """A damage table: one row per segment (``track``, ``segment``, ``length_m``, loads)."""

    keys: tuple[dict[str, str], ...]
    lengths_m: np.ndarray
    loads: tuple[str, ...]
    damage: np.ndarray  # (H, N)


def read_damage_table(path: str | Path) -> DamageTable:
    """Read ``track,segment,length_m,<load>...`` (docs/architecture.md §5.1 ``replay equivalent``).

    ``track`` and ``segment`` are names (any text); every other cell must be
    a non-negative number. Errors name the line and column.
    """
    p = Path(path)
    text = read_text(p, FileErrors(EquivalentTrackError, unreadable="cannot read as a text CSV"),
                     encoding="utf-8-sig")
    rows = list(csv.reader(text.splitlines()))
    if not rows:
        raise EquivalentTrackError(
            f"{p}: empty; expected the header track,segment,length_m,<load>...")
    header = [h.strip() for h in rows[0]]
    if header[:3] != ["track", "segment", "length_m"] or len(header) < 4:
        raise EquivalentTrackError(
            f"{p}: the header must start with track,segment,length_m and name at least one "
            f"load column; it is {','.join(header)}")
    loads = tuple(header[3:])
    keys, lengths, values = [], [], []
    for lineno, row in enumerate(rows[1:], start=2):
        if not row or all(not c.strip() for c in row):
            continue
        if len(row) != len(header):
            raise EquivalentTrackError(f"{p}, line {lineno}: {len(row)} cells, the header has "
                                       f"{len(header)} (a truncated file?)")
        nums = []
        for name, cell in zip(header[2:], row[2:], strict=True):
            try:
                x = float(cell)
            except ValueError:
                raise EquivalentTrackError(
                    f"{p}, line {lineno}, column {name!r}: {cell!r} is not a number "
                    "(missing values are not allowed)") from None
            if not math.isfinite(x) or x < 0:
                raise EquivalentTrackError(f"{p}, line {lineno}, column {name!r}: {cell!r} "
                                           "must be a finite number >= 0")
            nums.append(x)
        keys.append({"track": row[0].strip(), "segment": row[1].strip()})
        lengths.append(nums[0])
        values.append(nums[1:])
    if not keys:
        raise EquivalentTrackError(f"{p}: a header but no segments")
    seen = {(k["track"], k["segment"]) for k in keys}
    if len(seen) != len(keys):
        raise EquivalentTrackError(f"{p}: a (track, segment) pair appears twice")
    return DamageTable(tuple(keys), np.array(lengths), loads, np.array(values))


def _shares(p: float | Sequence[float] | np.ndarray, n_loads: int) -> np.ndarray:
    arr = np.broadcast_to(np.asarray(p, dtype=np.float64), (n_loads,)).copy()
    if not np.all(np.isfinite(arr)) or np.any((arr <= 0) | (arr > 1)):
        raise EquivalentTrackError(f"p must lie in (0, 1] for every load, got {arr.tolist()}")
    return arr


def _check_damage(d: np.ndarray) -> np.ndarray:
    d = np.asarray(d, dtype=np.float64)
    if d.ndim == 1:
        d = d[:, None]
    if d.ndim != 2 or d.shape[0] == 0 or d.shape[1] == 0:
        raise EquivalentTrackError("the damage table needs at least one segment and one load")
    if not np.all(np.isfinite(d)):
        bad = np.argwhere(~np.isfinite(d))[0]
        raise EquivalentTrackError(f"damage of segment {bad[0]}, load {bad[1]} is missing or "
                                   "not finite; every cell needs a value (0 for no damage)")
    if np.any(d < 0):
        bad = np.argwhere(d < 0)[0]
        raise EquivalentTrackError(f"damage of segment {bad[0]}, load {bad[1]} is negative "
                                   f"({d[bad[0], bad[1]]}); pseudo-damage is >= 0")
    zero = np.flatnonzero(d.sum(axis=0) <= 0)
    if zero.size:
        raise EquivalentTrackError(f"load column(s) {zero.tolist()} have zero total damage: "
                                   "no share of nothing can be kept; drop them")
    return d


def _solve(c: np.ndarray, a: np.ndarray, lb: np.ndarray, time_limit_s: float,
           presolve: bool, starts: csc_array | None = None
           ) -> tuple[np.ndarray | None, bool, float | None]:
    """One HiGHS run; ``starts`` (H x H, ``x_h - x_(h-1)``) adds the piece-start variables."""
    h = a.shape[1]
    if starts is None:
        constraints = [LinearConstraint(csc_array(a), lb, np.full(lb.size, np.inf))]
        integrality = np.ones(h)
    else:
        zeros = csc_array((a.shape[0], h))
        constraints = [
            LinearConstraint(hstack([csc_array(a), zeros]).tocsc(), lb,
                             np.full(lb.size, np.inf)),
            # y_h - (x_h - x_(h-1)) >= 0
            LinearConstraint(hstack([-starts, identity(h, format="csc")]).tocsc(),
                             np.zeros(h), np.full(h, np.inf)),
        ]
        integrality = np.concatenate([np.ones(h), np.zeros(h)])
    n = c.size
    res = milp(
        c,
        constraints=constraints,
        integrality=integrality,
        bounds=Bounds(np.zeros(n), np.ones(n)),
        options={"mip_rel_gap": 0.0, "time_limit": max(time_limit_s, 0.01), "disp": False,
                 "presolve": presolve},
    )
    x = None if res.x is None else np.rint(res.x[:h]).astype(bool)
    bound = getattr(res, "mip_dual_bound", None)
    return x, res.status == 0, None if bound is None else float(bound)


def count_pieces(selected: Sequence[int] | np.ndarray, follows: np.ndarray) -> int:
    """Pieces of a selection: runs of neighbouring segments (``follows``: see
    :func:`segment_follows`). ``selected``: ascending indices or a boolean mask."""
    x = np.asarray(selected)
    if x.dtype != bool:
        mask = np.zeros(follows.size, dtype=bool)
        mask[x.astype(np.int64)] = True
        x = mask
    prev = np.concatenate([[False], x[:-1]]) & follows
    return int(np.count_nonzero(x & ~prev))


def _greedy(shares: np.ndarray, need: np.ndarray, comp: np.ndarray) -> np.ndarray:
    """A feasible selection fast: add the segment that covers most unmet share,
    then drop segments (least damage first) that are not needed."""
    h = shares.shape[1]
    x = np.zeros(h, dtype=bool)
    remaining = need.copy()
    while np.any(remaining > 0):
        gain = np.minimum(shares, np.maximum(remaining, 0)[:, None]).sum(axis=0)
        gain[x] = -1.0
        j = int(np.argmax(gain))
        if gain[j] <= 0:
            break
        x[j] = True
        remaining -= shares[:, j]
    for j in np.flatnonzero(x)[np.argsort(comp[x])]:
        if np.all(shares[:, x].sum(axis=1) - shares[:, j] >= need):
            x[j] = False
    return x


def select_equivalent(damage: np.ndarray, p: float | Sequence[float] | np.ndarray,
                      *, time_limit_s: float = 60.0, lengths_m: np.ndarray | None = None,
                      follows: np.ndarray | None = None, join_m: float = 0.0
                      ) -> EquivalentSelection:
    """Choose the damage-equivalent segments (exact MILP, see the module docstring).

    Parameters
    ----------
    damage:
        Pseudo-damage per segment and load, shape (H, N) (or (H,) for one
        load); any non-negative unit per load.
    p:
        Share of each load's total damage to keep, in (0, 1]: a scalar for
        all loads or one value per load (Eq. 3.11).
    time_limit_s:
        Solver time limit; past it the best selection found is returned with
        ``optimal = False`` and the gap. A greedy cover is computed first, so
        there is always a feasible answer.
    lengths_m, follows, join_m:
        With ``join_m > 0``: minimise the written length (segment lengths
        ``lengths_m`` plus ``join_m`` per piece after the first; ``follows[h]``
        is True where segment ``h`` continues segment ``h - 1`` on the same
        track) instead of the count; see the module docstring.
    """
    d = _check_damage(damage)
    h, n_loads = d.shape
    share = _shares(p, n_loads)
    d_tot = d.sum(axis=0)
    target = share * d_tot
    t0 = time.perf_counter()
    a_cov = (d / d_tot).T  # (N, H): each row a load's shares
    comp = d.sum(axis=1)

    def feasible(x: np.ndarray) -> bool:
        return bool(np.all(d[x].sum(axis=0) >= target))

    if not (math.isfinite(join_m) and join_m >= 0):
        raise EquivalentTrackError(f"the join length must be >= 0 m, got {join_m}")
    starts: csc_array | None = None
    if join_m > 0:
        if lengths_m is None or follows is None:
            raise EquivalentTrackError("a join-aware selection needs the segments' lengths "
                                       "and which segment follows which")
        lengths = np.asarray(lengths_m, dtype=np.float64)
        fol = np.asarray(follows, dtype=bool).copy()
        if lengths.shape != (h,) or fol.shape != (h,) or not np.all(lengths > 0):
            raise EquivalentTrackError("lengths_m and follows need one entry per segment, "
                                       "lengths > 0")
        fol[0] = False
        eps = min(float(lengths.min()), join_m) / 20.0
        cost = np.concatenate([lengths - eps * comp / comp.sum(), np.full(h, join_m)])
        starts = csc_array(identity(h, format="csc")
                           - diags(fol[1:].astype(np.float64), -1, shape=(h, h), format="csc"))

        def value(x: np.ndarray) -> float:
            return float(cost[:h][x].sum() + join_m * count_pieces(x, fol))
    else:
        # Count first, d_comp second: the bonus of all segments together is 1/2,
        # less than one segment, so no loss in count is ever worth any gain in d_comp.
        cost = np.ones(h) - 0.5 * comp / comp.sum()

        def value(x: np.ndarray) -> float:
            return float(cost[x].sum())

    best = _greedy(a_cov, share, comp)
    if not feasible(best):  # rounding in the greedy's running sums: take everything
        best = np.ones(h, dtype=bool)
    # Two tries: HiGHS without its MIP presolve (fast on these dense covering
    # problems; with it, 10,000 x 20 tables overran the time limit by
    # minutes), then, if not proven and the table is small enough for
    # presolve to keep to its limit, with presolve for the time that is left.
    tries = [(False, time_limit_s / 3 if h * n_loads <= 50_000 else time_limit_s)]
    if h * n_loads <= 50_000:
        tries.append((True, time_limit_s))
    optimal, bound = False, None
    for presolve, until_s in tries:
        need = share.copy()
        for _ in range(_MAX_REPAIRS):
            remaining = min(until_s, time_limit_s) - (time.perf_counter() - t0)
            if remaining <= 0.05:
                break
            x, proven, try_bound = _solve(cost, a_cov, need, remaining, presolve, starts)
            if try_bound is not None:
                bound = try_bound if bound is None else max(bound, try_bound)
            if x is None:
                break
            if feasible(x):
                if value(x) < value(best) or np.array_equal(x, best):
                    best = x
                    optimal = optimal or proven
                break
            # The solver's tolerance let a share slip below p in float64: ask for the miss.
            need = need + np.maximum(target - d[x].sum(axis=0), 0) / d_tot + 1e-12
        if optimal:
            break
    best_value = value(best)
    gap = 0.0 if optimal else (
        max(0.0, (best_value - bound) / abs(best_value)) if bound is not None and best_value
        else float("nan"))
    d_res = d[best].sum(axis=0)
    return EquivalentSelection(
        selected=tuple(int(i) for i in np.flatnonzero(best)),
        d_res=d_res, d_tot=d_tot, share=d_res / d_tot, d_comp=float(d_res.sum()),
        optimal=optimal, gap=gap, solve_s=time.perf_counter() - t0,
    )


def segment_follows(keys: Sequence[Mapping[str, object]]) -> np.ndarray:
    """``follows[h]``: segment ``h`` continues segment ``h - 1`` on the same track.

    Segments are neighbours when their track is the same and their
    ``segment`` labels are consecutive integers (as :func:`segment_damage`
    numbers them); other labels never follow each other.
    """
    out = np.zeros(len(keys), dtype=bool)
    for h in range(1, len(keys)):
        a, b = keys[h - 1], keys[h]
        try:
            out[h] = a["track"] == b["track"] and int(str(b["segment"])) == int(
                str(a["segment"])) + 1
        except ValueError:
            out[h] = False
    return out


def selection_table(selection: EquivalentSelection, keys: Sequence[Mapping[str, object]],
                    lengths_m: np.ndarray) -> dict[str, Any]:
    """The ``replay equivalent --json`` document (docs/architecture.md §5.1 shape, extended)."""
    total = float(np.sum(lengths_m))
    chosen = float(np.sum(np.asarray(lengths_m)[list(selection.selected)]))
    return {
        "selected": [dict(keys[i]) for i in selection.selected],
        "segments": selection.segments,
        "length_m": chosen,
        "d_comp": selection.d_comp,
        "optimal": selection.optimal,
        "total_length_m": total,
        "length_share": chosen / total if total > 0 else None,
        "share_per_load": selection.share.tolist(),
        "gap": selection.gap,
        "solve_s": selection.solve_s,
    }


def segment_damage(tracks: Sequence[tuple[str, Mapping[str, np.ndarray]]], segment_m: float,
                   *, beta: float = 5.0, loads: Sequence[str] | None = None) -> DamageTable:
    """The damage table of simulated tracks cut into ``segment_m`` pieces (Eq. 3.4-3.6).

    Each track is ``(name, columns)`` with an ``s_m`` column (distance along
    the track) and load columns. Segment ``k`` holds the samples with
    ``k L <= s < (k+1) L``; its damage per load is the pseudo-damage of those
    samples (``sum L^beta``, repeated residue). Loads with zero total damage
    (e.g. longitudinal forces at constant speed) are left out.
    """
    from onboard.durability import damage

    if not segment_m > 0:
        raise EquivalentTrackError("--segment-m must be > 0")
    if not tracks:
        raise EquivalentTrackError("no tracks given")
    names = list(loads) if loads else [c for c in LOAD_COLUMNS if c in tracks[0][1]]
    keys: list[dict[str, str]] = []
    lengths: list[float] = []
    rows: list[list[float]] = []
    for name, cols in tracks:
        if "s_m" not in cols:
            raise EquivalentTrackError(f"track {name}: no s_m column (distance along the track)")
        missing = [n for n in names if n not in cols]
        if missing:
            raise EquivalentTrackError(f"track {name}: no column(s) {missing}")
        s = np.asarray(cols["s_m"], dtype=np.float64)
        if s.size < 2 or np.any(np.diff(s) < 0) or not np.all(np.isfinite(s)):
            raise EquivalentTrackError(f"track {name}: s_m must be finite and non-decreasing")
        seg = np.floor((s - s[0]) / segment_m).astype(np.int64)
        for k in range(int(seg[-1]) + 1):
            sel = seg == k
            if np.count_nonzero(sel) < 2:
                continue
            keys.append({"track": name, "segment": str(k)})
            lengths.append(min(segment_m, float(s[-1] - s[0]) - k * segment_m))
            rows.append([damage(np.asarray(cols[n])[sel], beta=beta).damage for n in names])
    d = np.array(rows, dtype=np.float64)
    keep = [i for i, _ in enumerate(names) if d[:, i].sum() > 0]
    if not keep:
        raise EquivalentTrackError("every load has zero damage on these tracks")
    return DamageTable(tuple(keys), np.array(lengths), tuple(names[i] for i in keep),
                       d[:, keep])


def shortened_profile(profiles: Mapping[str, tuple[np.ndarray, np.ndarray]],
                      selected: Sequence[Mapping[str, str]], segment_m: float,
                      ds_m: float, run_m: float = 10.0) -> np.ndarray:
    """Elevation of the selected segments in order, each between flat run-in
    and run-out of ``run_m`` (thesis Fig. 3.12).

    For simulating every segment alone, as the thesis did; a road to ride
    from start to end is :func:`replay.short_track.layout_short_track`
    (merged neighbours, continuous joins, one run-in and run-out).

    ``profiles`` maps a track name to ``(s_m, z_m)`` of its road. Each
    segment is cut out, its straight line between its end points removed (so
    it starts and ends at 0 and the joins have no step; over 15 m that line
    is below the wavelengths that load the wheels), resampled at ``ds_m``.
    """
    flat = np.zeros(max(1, round(run_m / ds_m)))
    parts = [flat]
    for key in selected:
        s, z = profiles[key["track"]]
        k = int(key["segment"])
        lo, hi = s[0] + k * segment_m, min(s[0] + (k + 1) * segment_m, s[-1])
        grid = np.arange(lo, hi + 0.5 * ds_m, ds_m)
        piece = np.interp(grid, s, z)
        piece -= np.linspace(piece[0], piece[-1], piece.size)
        parts += [piece, flat]
    return np.concatenate(parts)
