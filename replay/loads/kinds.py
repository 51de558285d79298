"""The registry of the lateral and longitudinal kinds of damage matrix.

:mod:`replay.loads.matrix` builds every kind with one machinery (seeds,
statistics, cache, executors, service rule); what differs per kind is a
:class:`replay.loads.cell.KindSpec` (the rows, the loads and the
load-time-function column each is read from, which cells are valid, the
reference cell, the cell simulation and the seconds the onboard unit counts
for one manoeuvre), which each kind's module defines as its ``SPEC``
(:mod:`replay.loads.lateral`, :mod:`replay.loads.longitudinal`). The
vertical kind is the matrix module's own.

Imports the kind modules (which import neither this registry nor the matrix
module: both build on :mod:`replay.loads.cell`).
"""

from __future__ import annotations

from replay.loads import lateral, longitudinal
from replay.loads.cell import KindSpec

__all__ = ["SPECS", "spec"]

#: The kind spec of each kind but the vertical one, by kind.
SPECS: dict[str, KindSpec] = {"lateral": lateral.SPEC, "longitudinal": longitudinal.SPEC}


def spec(kind: str) -> KindSpec:
    """The :class:`replay.loads.cell.KindSpec` of ``"lateral"`` or ``"longitudinal"``."""
    try:
        return SPECS[kind]
    except KeyError:
        raise ValueError(f"no kind spec for {kind!r}") from None
