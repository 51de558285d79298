"""Vertical damage-score matrices d_ij from the built-in load model (thesis Section 4.2.2).

For every ISO 8608 class ``i`` and speed bin ``j`` (Table 4.2) the model
rides a straight road of ``length_m`` (200 m, as in the thesis: short
enough to have constant variance) at constant speed, for several road
seeds; each load's pseudo-damage (``sum L^beta`` on rainflow amplitudes,
repeated residue, :func:`onboard.durability.damage`) is taken per window
of ``window_s`` (1 s). A cell holds the median of those per-second damages
(and the minimum and maximum, Table 4.7), so that ``d_tot = sum n_ij d_ij``
with ``n_ij`` in seconds (Eq. 4.2).

Service, special and misuse (thesis Section 2.2.1 and Fig. 4.10). A cell
holds a value only if riding it is service load. Chapter 2 defines the
categories by load and damage: a *misuse* event exceeds a permissible load;
a *special* event causes over-proportional damage on a short segment. So a
cell is

- misuse when its maximum load (over all its seeds) exceeds the misuse
  limit: by default the highest load of the thesis' representative special
  events (kerb, sleeper, bumper, groove at the speeds of Table 2.3,
  :mod:`replay.loads.special_events`) ridden by the same model, which is
  where Fig. 4.10 puts the lower limit of misuse (``misuse_limits_n``
  overrides it per load);
- special when its maximum load exceeds a *measured* service limit
  (``service_limits_n`` or ``service_factor`` times the static load: the
  thesis took the highest load of a service-load campaign, Fig. 4.10), or
  when its damage per second exceeds ``special_damage_ratio`` times the
  model's own class B at 10 m/s cell (the thesis leaves that threshold to the
  manufacturer, Section 2.5); both are off by default, since without a
  campaign there is nothing to set them from;
- service otherwise. Time with a tyre off the road is not a category of the
  thesis; it shows as the landing loads. ``max_lift_off_share`` (off by
  default) can still null cells with more flight than that.

Build results carry each cell's category (:class:`MatrixSet`).

Before the 200 m that count, the bike rides ``run_in_s`` of the same road
so that the start transient is not counted. Cells are independent: they
run on any ``concurrent.futures``-style executor (a local process pool or
a Dask client) and are cached on disk by a hash of the model
(:meth:`replay.loads.model.LoadModel.key`, which holds
:data:`replay.loads.model.MODEL_VERSION`: cells of an older model are never
served), the matrix settings, the cell and the seed.

Three kinds share this machinery (``kind`` of :func:`build_matrix_set`):
``"vertical"`` (the cells above), ``"lateral"`` (the thesis' standard curve
per curvature x speed cell, :mod:`replay.loads.lateral`) and
``"longitudinal"`` (a standard braking or acceleration per acceleration x
speed cell, :mod:`replay.loads.longitudinal`): the same statistics over
road seeds, the same cache, executors and service rule. Their cells hold
the damage of one of the manoeuvre's seconds as the onboard unit counts
them (``MatrixSet.counted_s``).

Imports numpy, :mod:`onboard` and :mod:`replay`.
"""

from __future__ import annotations

import hashlib
import json
import os
from collections.abc import Callable, Iterable
from concurrent.futures import Executor
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from onboard.damage_matrix import KINDS, DamageMatrix
from onboard.durability import damage
from onboard.histograms import ROAD_CLASSES, SPEED_BINS_MPS
from onboard.iso8608 import gd_n0_m3
from onboard.simulation.road import fft_road_m
from replay.loads import kinds as kind_specs
from replay.loads.cell import (
    LOADS,
    CellResult,
    MatrixSettings,
    loads_of,
    manoeuvre_cell,
    manoeuvre_road_m,
)
from replay.loads.model import G_MPS2, LoadModel, LoadModelError, simulate_loads
from replay.loads.special_events import special_event_maxima

__all__ = [
    "CATEGORIES",
    "KINDS",
    "LOADS",
    "REFERENCE_CELL",
    "CellResult",
    "MatrixSet",
    "MatrixSettings",
    "build_matrices",
    "build_matrix_set",
    "cell_key",
    "loads_of",
    "manoeuvre_cell",
    "manoeuvre_road_m",
    "simulate_cell",
    "static_loads",
]

#: Load categories of a cell (thesis Section 2.2.1, Fig. 4.10).
CATEGORIES: tuple[str, ...] = ("service", "special", "misuse")
#: Class and speed of the thesis' reference cell (Table 4.6: B at 10 m/s).
REFERENCE_CELL: tuple[int, float] = (1, 10.0)


def static_loads(model: LoadModel) -> dict[str, float]:
    """Static value of each load at rest (N)."""
    v = model.vehicle
    front, rear = model.static_loads_n()
    sprung_f = v.sprung_mass_kg * G_MPS2 * v.cog_to_rear_m / v.wheelbase_m
    sprung_r = v.sprung_mass_kg * G_MPS2 * v.cog_to_front_m / v.wheelbase_m
    return {"fz_front_n": front, "fz_rear_n": rear, "fs_front_n": sprung_f,
            "fs_rear_n": sprung_r}


def simulate_cell(model: LoadModel, class_index: int, speed_mps: float, seed: int,
                  settings: MatrixSettings) -> CellResult:
    """Ride one cell's road with one seed and reduce it to per-window damages."""
    run_in_m = speed_mps * settings.run_in_s
    total_m = run_in_m + settings.length_m + model.vehicle.wheelbase_m + 1.0
    n = int(np.ceil(total_m / settings.ds_m)) + 1
    road_seed = seed * 1000 + class_index * 37 + round(speed_mps)
    z = fft_road_m(n, settings.ds_m, gd_n0_m3(class_index), seed=road_seed)
    s = np.arange(n) * settings.ds_m
    duration = (run_in_m + settings.length_m) / speed_mps
    res = simulate_loads(model, s, z, np.array([0.0, duration]),
                         np.array([speed_mps, speed_mps]))
    keep = res.t_s >= settings.run_in_s
    per = max(1, round(settings.window_s * res.fs_hz))
    out_d: dict[str, list[float]] = {}
    out_max: dict[str, float] = {}
    for load in LOADS:
        x = res.columns[load][keep]
        n_win = x.size // per
        out_d[load] = [damage(x[k * per:(k + 1) * per], beta=settings.beta).damage
                       for k in range(n_win)]
        out_max[load] = float(np.max(np.abs(x)))
    counted = float(np.sum(keep)) / res.fs_hz
    lift = max(res.lift_off_s) / max(counted, 1e-9)
    return CellResult(class_index, float(speed_mps), seed, out_d, out_max, min(lift, 1.0))


def cell_key(model: LoadModel, settings: MatrixSettings, class_index: int, speed_mps: float,
             seed: int, kind: str = "vertical") -> str:
    """Cache key of one cell and seed of ``kind`` (the model's key holds its version)."""
    doc: dict[str, Any] = {"model": model.key(), "settings": settings.key_fields(kind),
                           "cell": [class_index, speed_mps, seed], "version": 2}
    if kind != "vertical":
        doc.update(kind=kind, version=kind_specs.spec(kind).version)
    return hashlib.sha256(json.dumps(doc, sort_keys=True).encode()).hexdigest()[:32]


def _run_cell(args: tuple[str, LoadModel, int, float, int, MatrixSettings]) -> CellResult:
    kind, *rest = args
    if kind == "vertical":
        return simulate_cell(*rest)  # type: ignore[arg-type]
    return kind_specs.spec(kind).simulate(*rest)


def _cached(cache_dir: Path | None, key: str) -> CellResult | None:
    if cache_dir is None:
        return None
    path = cache_dir / f"{key}.json"
    try:
        return CellResult(**json.loads(path.read_text()))
    except (OSError, ValueError, TypeError):
        return None  # missing or damaged: simulate again


def _store(cache_dir: Path | None, key: str, cell: CellResult) -> None:
    if cache_dir is None:
        return
    cache_dir.mkdir(parents=True, exist_ok=True)
    tmp = cache_dir / f".{key}.{os.getpid()}.tmp"
    tmp.write_text(json.dumps(asdict(cell)))
    os.replace(tmp, cache_dir / f"{key}.json")


@dataclass(frozen=True)
class MatrixSet:
    """Matrices, the category of every cell and the limits that decided them.

    ``matrices[load][statistic]``; ``categories[load]`` a rows x 12 array of
    :data:`CATEGORIES` names (``""`` where a lateral cell is outside ``J(i)``);
    ``misuse_limits_n`` / ``service_limits_n`` the limits applied (N; a
    service limit only where one was given); ``special_damage`` the damage per
    second above which a cell is special (N^beta; only where
    ``special_damage_ratio`` was given). ``counted_s``: for the lateral and
    longitudinal kinds, the seconds the onboard unit counts for one manoeuvre
    of each cell (the divisor of its damage; NaN outside the valid cells),
    None for the vertical kind, whose cells are 1 s windows.
    """

    matrices: dict[str, dict[str, DamageMatrix]]
    categories: dict[str, np.ndarray]
    misuse_limits_n: dict[str, float]
    service_limits_n: dict[str, float]
    special_damage: dict[str, float]
    kind: str = "vertical"
    counted_s: np.ndarray | None = None

    def counts(self, load: str) -> dict[str, int]:
        """Cells per category for one load."""
        cat = self.categories[load]
        return {c: int(np.sum(cat == c)) for c in CATEGORIES}


def build_matrices(model: LoadModel, settings: MatrixSettings | None = None, *,
                   executor: Executor | None = None, cache_dir: str | Path | None = None,
                   progress: Callable[[float, str], None] | None = None,
                   loads: Iterable[str] | None = None, counts: dict[str, int] | None = None,
                   kind: str = "vertical") -> dict[str, dict[str, DamageMatrix]]:
    """All matrices of ``kind``: ``{load: {"median": m, "min": m, "max": m}}``.

    ``executor`` runs the cells (``map`` is used); ``None`` runs them here.
    ``counts``, if given, receives ``cells`` (cell-seed runs in all),
    ``from_cache`` and ``simulated``.
    """
    return build_matrix_set(model, settings, executor=executor, cache_dir=cache_dir,
                            progress=progress, loads=loads, counts=counts, kind=kind).matrices


def _cell_label(kind: str, row: int, speed_mps: float) -> str:
    if kind == "vertical":
        return f"{ROAD_CLASSES[row]} at {speed_mps:.0f} m/s"
    return f"{kind_specs.spec(kind).row_label(row)} at {speed_mps:.0f} m/s"


def _static_of(model: LoadModel, column: str) -> float:
    """The static value of a load column (N); a tyre's lateral or longitudinal force
    is measured against the wheel's static vertical load."""
    static = static_loads(model)
    return static.get(column, static[column.replace("fy_", "fz_").replace("fx_", "fz_")])


def build_matrix_set(model: LoadModel, settings: MatrixSettings | None = None, *,
                     executor: Executor | None = None, cache_dir: str | Path | None = None,
                     progress: Callable[[float, str], None] | None = None,
                     loads: Iterable[str] | None = None, counts: dict[str, int] | None = None,
                     kind: str = "vertical") -> MatrixSet:
    """:func:`build_matrices` with the category of every cell (:class:`MatrixSet`)."""
    cfg = settings or MatrixSettings()
    if kind not in KINDS:
        raise LoadModelError(f"unknown kind {kind!r}; one of {', '.join(KINDS)}")
    every = loads_of(kind)
    wanted = tuple(every if loads is None else loads)
    unknown = set(wanted) - set(every)
    if unknown:
        raise LoadModelError(f"unknown loads {sorted(unknown)}; the model gives {list(every)} "
                             f"for {kind} matrices")
    if kind == "vertical":
        n_rows, valid, columns = len(ROAD_CLASSES), np.ones((8, 12), bool), {
            name: name for name in LOADS}
        ref_row, ref_v = REFERENCE_CELL
        counted = None
    else:
        spec = kind_specs.spec(kind)
        n_rows, valid, columns = len(spec.rows), spec.valid, dict(spec.loads)
        ref_row, ref_v = spec.reference_cell
        counted = np.full(valid.shape, np.nan)
        for i, j in zip(*np.nonzero(valid), strict=True):
            counted[i, j] = spec.counted_seconds(model, int(i), float(SPEED_BINS_MPS[j]))
    cache = Path(cache_dir) if cache_dir is not None else None
    jobs = [(ci, v, seed) for ci in range(n_rows) for vj, v in enumerate(SPEED_BINS_MPS)
            if valid[ci, vj] for seed in range(cfg.seeds)]
    results: dict[tuple[int, float, int], CellResult] = {}
    todo = []
    for job in jobs:
        hit = _cached(cache, cell_key(model, cfg, *job, kind=kind))
        if hit is not None:
            results[job] = hit
        else:
            todo.append(job)
    done = len(results)
    if counts is not None:
        counts.update(cells=len(jobs), from_cache=done, simulated=len(todo))
    if progress:
        progress(done / len(jobs), f"{done} of {len(jobs)} cells from the cache")
    mapper = executor.map if executor is not None else map
    for cell in mapper(_run_cell, [(kind, model, ci, v, s, cfg) for ci, v, s in todo]):
        job = (cell.class_index, cell.speed_mps, cell.seed)
        results[job] = cell
        _store(cache, cell_key(model, cfg, *job, kind=kind), cell)
        done += 1
        if progress:
            progress(done / len(jobs), f"cell {_cell_label(kind, cell.class_index, cell.speed_mps)}"
                                       f", seed {cell.seed}")
    needs_events = [n for n in wanted if n not in cfg.misuse_limits_n
                    and columns[n] in ("fz_front_n", "fz_rear_n", "fs_front_n", "fs_rear_n")]
    events = special_event_maxima(model) if needs_events else {}
    misuse = {name: float(cfg.misuse_limits_n.get(name, events.get(columns[name], np.inf)))
              for name in wanted}
    service: dict[str, float] = {}
    for name in wanted:
        if name in cfg.service_limits_n:
            service[name] = float(cfg.service_limits_n[name])
        elif cfg.service_factor is not None:
            service[name] = cfg.service_factor * _static_of(model, columns[name])
    shape = (n_rows, len(SPEED_BINS_MPS))
    special: dict[str, float] = {}
    out: dict[str, dict[str, DamageMatrix]] = {}
    categories: dict[str, np.ndarray] = {}
    per_unit = np.ones(shape) if counted is None else counted
    for load in wanted:
        if cfg.special_damage_ratio is not None:
            vj_ref = SPEED_BINS_MPS.index(ref_v)
            ref = np.concatenate([results[(ref_row, ref_v, s)].damage_per_window[load]
                                  for s in range(cfg.seeds)]) / per_unit[ref_row, vj_ref]
            special[load] = cfg.special_damage_ratio * float(np.median(ref))
        stats = {k: np.full(shape, np.nan) for k in ("median", "min", "max")}
        cat = np.full(shape, "", dtype=object)
        cat[valid] = "service"
        for ci in range(shape[0]):
            for vj, v in enumerate(SPEED_BINS_MPS):
                if not valid[ci, vj]:
                    continue
                cells = [results[(ci, v, s)] for s in range(cfg.seeds)]
                peak = max(c.max_load_n[load] for c in cells)
                d = np.concatenate([c.damage_per_window[load] for c in cells]) / per_unit[ci, vj]
                median = float(np.median(d)) if d.size else np.nan
                if peak > misuse[load]:
                    cat[ci, vj] = "misuse"
                elif (peak > service.get(load, np.inf) or median > special.get(load, np.inf)
                      or max(c.lift_off_share for c in cells) > cfg.max_lift_off_share):
                    cat[ci, vj] = "special"
                if cat[ci, vj] != "service" or not d.size:
                    continue  # special or misuse load: no service cell
                stats["median"][ci, vj] = median
                stats["min"][ci, vj] = d.min()
                stats["max"][ci, vj] = d.max()
        categories[load] = cat
        rule = f"misuse above {misuse[load]:.0f} N" if np.isfinite(misuse[load]) else (
            "no misuse limit")
        if load in service:
            rule += f", special above {service[load]:.0f} N"
        if load in special:
            rule += f" or {cfg.special_damage_ratio:g} x the damage of the reference cell"
        if kind == "vertical":
            how = (f"{cfg.length_m:.0f} m per cell, {cfg.seeds} seeds, {cfg.window_s:g} s "
                   "windows")
        else:
            how = (f"{kind_specs.spec(kind).manoeuvre}, road {cfg.road_class or 'smooth'}, "
                   f"{cfg.seeds} seeds, per second the onboard unit counts")
        source = (f"motoprofile built-in model v{model.key()['version']} ({model.vehicle.name}; "
                  f"{how}, beta {cfg.beta:g}; {rule}); damage in N^beta")
        out[load] = {k: DamageMatrix.from_array(load, kind, a, statistic=k, source=source)
                     for k, a in stats.items()}
    return MatrixSet(matrices=out, categories=categories, misuse_limits_n=misuse,
                     service_limits_n=service, special_damage=special, kind=kind,
                     counted_s=counted)
