"""The lateral and longitudinal kinds of damage matrix: axes, loads, manoeuvre, divisor.

:mod:`replay.loads.matrix` builds every kind with one machinery (seeds,
statistics, cache, executors, service rule); what differs per kind is
gathered here as a :class:`KindSpec`: the rows, the loads and the
load-time-function column each is read from, which cells are valid, the
reference cell, the cell simulation and the seconds the onboard unit counts
for one manoeuvre (:mod:`replay.loads.lateral`,
:mod:`replay.loads.longitudinal`). The vertical kind is the matrix module's
own.

Imports numpy; the kind modules on first use (they import the matrix module).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import cache
from typing import Any

import numpy as np

__all__ = ["KindSpec", "spec"]


@dataclass(frozen=True, eq=False)
class KindSpec:
    """What a kind of matrix is made of (see the module docstring).

    ``loads`` maps each matrix load to its load-time-function column;
    ``valid`` is the rows x 12 mask of the cells that get a value;
    ``simulate(model, row, speed_mps, seed, settings)`` gives a
    :class:`replay.loads.matrix.CellResult` whose ``damage_per_window``
    holds the damage of the whole manoeuvre (one value per seed);
    ``counted_seconds(model, row, speed_mps)`` the seconds the onboard unit
    counts for it, the divisor that makes the cell a damage per second.
    """

    kind: str
    rows: tuple[float, ...]
    row_unit: str
    loads: dict[str, str]
    valid: np.ndarray
    reference_cell: tuple[int, float]
    version: int
    manoeuvre: str
    simulate: Callable[..., Any]
    counted_seconds: Callable[..., float]

    def row_label(self, row: int) -> str:
        """A row for messages, e.g. ``0.0245 1/m`` or ``-4.9 m/s^2``."""
        return f"{self.rows[row]:.4g} {self.row_unit}"


@cache
def spec(kind: str) -> KindSpec:
    """The :class:`KindSpec` of ``"lateral"`` or ``"longitudinal"``."""
    if kind == "lateral":
        from replay.loads import lateral

        return lateral.SPEC
    if kind == "longitudinal":
        from replay.loads import longitudinal

        return longitudinal.SPEC
    raise ValueError(f"no kind spec for {kind!r}")
