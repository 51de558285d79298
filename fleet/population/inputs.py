"""What a population run reads: damage matrices (files or the fleet database) and the real fleet.

Matrices of one statistic (median unless asked otherwise): the statistic is
part of what a matrix is, and a population is scored with one. From files:
each argument is a ``motoprofile.damage-matrix/1`` JSON file or a folder of
them (``replay damage-matrix -o DIR`` writes ``<load>.json``,
``<load>.min.json`` and ``<load>.max.json``); the matrices of the chosen
statistic are used and the others skipped, so ``DIR``, ``DIR/*.json`` and
named files all work. Two different matrices for one load and statistic are
an error. From the database: the newest version of every load's series of
that statistic.

The real fleet: every stored customer's damage score and uncovered seconds
with the same matrices (:func:`fleet.services.ranking.score_cells`, the
ranking's own maths over the stored cells) and its distance.

Imports numpy, :mod:`onboard.damage_matrix` and :mod:`fleet` (errors,
repositories, services).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from fleet.db.engine import Database
from fleet.errors import FleetConfigError, NotFound
from fleet.repositories import customers as customers_repo
from fleet.services.matrices import bound_problems, list_matrices
from fleet.services.ranking import score_cells
from onboard.damage_matrix import DamageMatrix, read_damage_matrix, to_json_dict

__all__ = ["POPULATION_KINDS", "FleetScores", "fleet_scores", "matrices_from_files", "select_loads",
           "stored_matrices"]


@dataclass(frozen=True)
class FleetScores:
    """The stored customers: ``vehicle_id`` (M,), ``distance_m`` (M,) and, per matrix
    (columns), ``damage_score`` and ``uncovered_s`` (M, L) over all their logs."""

    vehicle_id: tuple[str, ...]
    distance_m: np.ndarray
    damage_score: np.ndarray
    uncovered_s: np.ndarray

    def per_1000_km(self) -> np.ndarray:
        """Scores per 1,000 km (0 for a customer without distance, as the ranking does)."""
        km = self.distance_m[:, None] / 1e6
        return np.divide(self.damage_score, km, out=np.zeros_like(self.damage_score),
                         where=km > 0)


def matrices_from_files(paths: Sequence[str | Path],
                        statistic: str = "median") -> list[tuple[DamageMatrix, str]]:
    """Every matrix of ``statistic`` that the files and folders hold, with the file it
    came from (see the module docstring)."""
    files: list[Path] = []
    for raw in paths:
        p = Path(raw)
        if p.is_dir():
            found = sorted(p.glob("*.json"))
            if not found:
                raise FleetConfigError(f"{p}: no <load>.json damage matrices in this folder "
                                       "(write them with 'motoprofile replay damage-matrix "
                                       f"-o {p}')")
            files += found
        else:
            files.append(p)
    out: list[tuple[DamageMatrix, str]] = []
    seen: dict[str, tuple[DamageMatrix, str]] = {}
    others: set[str] = set()
    for f in files:
        m = read_damage_matrix(f)
        too_large = bound_problems(to_json_dict(m))
        if too_large:  # the bound the service puts on stored matrices: scores stay finite
            raise FleetConfigError(f"{f}: {too_large[0]}")
        if m.statistic != statistic:
            others.add(m.statistic)
            continue
        if m.load in seen:
            if seen[m.load][0] == m:  # <load>.json is <load>.max.json with --statistic max
                continue
            raise FleetConfigError(f"two {statistic} matrices for load {m.load!r}: "
                                   f"{seen[m.load][1]} and {f}; give one of them")
        seen[m.load] = (m, str(f))
        out.append((m, str(f)))
    if files and not out:
        raise FleetConfigError(
            f"no {statistic} damage matrix among {', '.join(map(str, paths))} (they hold "
            f"{', '.join(sorted(others))}): pass --statistic {sorted(others)[0]} or give the "
            f"{statistic} matrices")
    return out


POPULATION_KINDS = ("vertical", "lateral")
"""The kinds of damage matrix a synthetic population has histograms for."""


def stored_matrices(db: Database, statistic: str = "median") -> list[tuple[DamageMatrix, str]]:
    """The newest matrix of every load's ``statistic`` series in the database, with
    ``version N`` as origin."""
    return [(s.matrix, f"version {s.version}") for s in list_matrices(db, statistic)]


def select_loads(matrices: Sequence[tuple[DamageMatrix, str]],
                 loads: Sequence[str] | None) -> list[tuple[DamageMatrix, str]]:
    """The matrices of ``loads`` in that order (for None: all of the kinds a synthetic
    population has histograms of, vertical and lateral; the personas have no
    longitudinal model, so a longitudinal load named here is refused)."""
    if not matrices:
        raise NotFound("no damage matrices: import some with 'motoprofile fleet matrices "
                       "import' or give --matrices DIR")
    if not loads:
        modelled = [(m, o) for m, o in matrices if m.kind in POPULATION_KINDS]
        if not modelled:
            raise NotFound("no vertical or lateral damage matrix, the kinds a synthetic "
                           "population is scored with")
        return modelled
    by_load = {m.load: (m, o) for m, o in matrices}
    missing = [x for x in loads if x not in by_load]
    if missing:
        raise NotFound(f"no damage matrix for load(s) {', '.join(missing)}; there are: "
                       f"{', '.join(by_load)}")
    other = [x for x in loads if by_load[x][0].kind not in POPULATION_KINDS]
    if other:
        raise FleetConfigError(f"load(s) {', '.join(other)}: a synthetic population has no "
                               "longitudinal histograms (the personas have no braking "
                               "model); rank the real fleet with 'fleet rank --kind "
                               "longitudinal'")
    return [by_load[x] for x in dict.fromkeys(loads)]


def fleet_scores(db: Database, matrices: Sequence[DamageMatrix]) -> FleetScores:
    """Every stored customer scored with ``matrices`` (see the module docstring)."""
    with db.session() as s:
        rows = customers_repo.ranking_rows(s)
    score, uncovered = score_cells(rows.cells, matrices)
    return FleetScores(tuple(rows.vehicle_id), np.asarray(rows.distance_m, dtype=float),
                       score, uncovered)
