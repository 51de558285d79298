"""The thesis' enumeration of damage-equivalent selections: a brute-force test oracle.

Thesis Section 3.2.3 tries combinations of segments by size and keeps the
one with the highest compound damage ``d_comp`` that keeps the share ``p``
of every load (Eq. 3.10-3.13). It is exponential in the number of segments;
:func:`replay.equivalent.select_equivalent` (an exact MILP) is what the
package uses, and ``tests/replay/test_equivalent.py`` and
``bench/equivalent.py`` check it against this on small tables.

Test support, not shipped in the wheel (it was
``replay.equivalent.enumerate_selection``). Imports numpy and
:mod:`replay.equivalent` (its checks of the table and of ``p``, so that both
refuse the same inputs).
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence

import numpy as np

from replay.equivalent import EquivalentTrackError, _check_damage, _shares

__all__ = ["enumerate_selection"]


def enumerate_selection(damage: np.ndarray, p: float | Sequence[float] | np.ndarray,
                        max_segments: int = 20) -> tuple[tuple[int, ...], float]:
    """The thesis' algorithm: try combinations by size, keep the highest d_comp.

    Exponential; a test oracle for small tables (``H <= max_segments``).
    Returns ``(selected, d_comp)``.
    """
    d = _check_damage(damage)
    h, n_loads = d.shape
    if h > max_segments:
        raise EquivalentTrackError(
            f"enumeration of {h} segments is too slow; use select_equivalent")
    target = _shares(p, n_loads) * d.sum(axis=0)
    comp = d.sum(axis=1)
    for k in range(1, h + 1):
        best: tuple[int, ...] | None = None
        best_comp = -np.inf
        for combo in itertools.combinations(range(h), k):
            idx = list(combo)
            if np.all(d[idx].sum(axis=0) >= target) and comp[idx].sum() > best_comp:
                best, best_comp = combo, float(comp[idx].sum())
        if best is not None:
            return best, best_comp
    raise EquivalentTrackError("no selection reaches the target (cannot happen for p <= 1)")
