"""How well damage-score matrices predict measured damage (thesis Table 4.9).

Given measured (or simulated) wheel loads of a ride and the classified log
of the same ride, the matrix estimate of each load's pseudo-damage is
``sum_ij n_ij d_ij`` over the log's vertical histogram (Eq. 4.2) and the
measured pseudo-damage is the rainflow damage of the whole load signal
(``sum L^beta``, repeated residue). Their quotient, for the minimum, median
and maximum matrices, is what Table 4.9 reports: near 1 for the median
means the matrices rank customers on the right scale. Seconds in null
(special/misuse) cells have no score and are reported, not counted as zero:
read a quotient with its uncovered share beside it.

What the quotient leaves out by construction (so a quotient of 1 is not the
target for every load): the matrices hold the *median* damage per second of
a cell, while a ride's damage is the *sum* over its seconds, so a cell whose
per-second damages are skewed contributes its median, not its mean (8-16 %
less on rough roads for the shipped bike); the cells are ridden at constant
speed on a straight road, so load transfer under braking and acceleration
and everything curves do are not in them (the thesis says so for F_X,
Section 4.3.1); and the ride's road is another realisation of the same PSD.

:func:`check_ride` reads the three inputs from their files (the form
``replay check-matrix`` and the demo have them in); :func:`matrix_quotients`
works on loaded data.

Imports numpy and :mod:`onboard`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from onboard.classified_log import ClassifiedLog, read_classified_log
from onboard.csvio import read_csv_columns
from onboard.damage_matrix import DamageMatrix, damage_scores, read_damage_matrix
from onboard.durability import damage
from replay.loads.model import LoadModelError

__all__ = ["MatrixCheck", "check_ride", "matrix_quotients", "read_matrix_folder"]


@dataclass(frozen=True)
class MatrixCheck:
    """One load: measured damage, estimates and quotients per statistic."""

    load: str
    measured: float
    estimate: dict[str, float]
    quotient: dict[str, float]
    uncovered_s: float
    counted_s: float

    @property
    def uncovered_share(self) -> float:
        """Share of the ride's classified seconds in cells without a damage score."""
        total = self.uncovered_s + self.counted_s
        return self.uncovered_s / total if total > 0 else 0.0


def matrix_quotients(loads: Mapping[str, np.ndarray], log: ClassifiedLog,
                     matrices: Mapping[str, Mapping[str, DamageMatrix]], *,
                     beta: float = 5.0) -> list[MatrixCheck]:
    """Table 4.9 quotients for every load that has both a signal and matrices.

    ``loads`` maps load names to the measured signal (N); ``matrices`` maps
    load names to ``{"min": m, "median": m, "max": m}`` (any subset).
    """
    counts = log.histograms.vertical.counts_array()
    out = []
    for load, by_stat in matrices.items():
        if load not in loads:
            continue
        x = np.asarray(loads[load], dtype=np.float64)
        x = x[np.isfinite(x)]
        if x.size < 2:
            raise LoadModelError(f"{load}: fewer than two finite samples")
        measured = damage(x, beta=beta).damage
        if measured <= 0:
            raise LoadModelError(f"{load}: the measured signal has no damage (a constant?)")
        est, quo = {}, {}
        scores = None
        for stat, m in by_stat.items():
            if m.kind != "vertical":
                raise LoadModelError(f"{load}: only vertical matrices pair with the class "
                                     "x speed histogram")
            scores = damage_scores(counts, m)
            est[stat] = float(scores.damage_score[0])
            quo[stat] = est[stat] / measured
        if scores is None:
            continue
        out.append(MatrixCheck(load, measured, est, quo, float(scores.uncovered_s[0]),
                               float(scores.counted_s[0])))
    if not out:
        raise LoadModelError("no load has both a signal and a matrix: check the names "
                             f"(signals {sorted(loads)}, matrices {sorted(matrices)})")
    return out


def read_matrix_folder(folder: str | Path, kind: str | None = None
                       ) -> dict[str, dict[str, DamageMatrix]]:
    """``{load: {statistic: matrix}}`` of a folder, by what each file says it holds.

    ``replay damage-matrix -o DIR`` writes ``<load>.<statistic>.json`` and
    ``<load>.json`` (one of them again): the same (load, statistic) twice is
    fine if both files agree; different values are refused. ``kind``, if
    given, keeps only the matrices of that kind (the three kinds' loads have
    different names, so one folder may hold all of them).
    """
    path = Path(folder)
    if not path.is_dir():
        raise LoadModelError(f"{path}: no such folder of damage matrices; write one with "
                             "'motoprofile replay damage-matrix -o DIR'")
    out: dict[str, dict[str, DamageMatrix]] = {}
    seen: dict[tuple[str, str], Path] = {}
    for file in sorted(path.glob("*.json")):
        m = read_damage_matrix(file)
        if kind is not None and m.kind != kind:
            continue
        key = (m.load, m.statistic)
        if key in seen and out[m.load][m.statistic].values != m.values:
            raise LoadModelError(f"{seen[key].name} and {file.name} both hold the "
                                 f"{m.statistic} matrix of {m.load} with different values: "
                                 "keep one")
        seen.setdefault(key, file)
        out.setdefault(m.load, {})[m.statistic] = m
    if not out:
        what = f"{kind} damage matrices" if kind else "damage matrices"
        raise LoadModelError(f"{path}: no {what} (*.json) in it")
    return out


def check_ride(loads_csv: str | Path, log_json: str | Path, matrices: str | Path, *,
               beta: float = 5.0) -> list[MatrixCheck]:
    """Table 4.9 for a ride from files: the loads CSV, its classified log, a matrix folder.

    Refuses a log and loads that are not one ride
    (:func:`replay.ride_file.check_one_ride`). Each :class:`MatrixCheck`
    carries the quotients per statistic and the ride's uncovered share
    (:attr:`MatrixCheck.uncovered_share`).
    """
    from replay.ride_file import check_one_ride

    loads = read_csv_columns(loads_csv)
    log = read_classified_log(log_json)
    check_one_ride(loads_csv, loads, log, Path(log_json).name)
    return matrix_quotients(loads, log, read_matrix_folder(matrices, "vertical"), beta=beta)
