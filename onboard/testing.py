"""Test helpers for onboard: hostile inputs made from good ones.

Only for ``tests/`` and ``bench/``; production code imports nothing from
here (an import-linter contract, docs/architecture.md §2.1). The ride
simulator that tests use too is :mod:`onboard.simulation`.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

__all__ = ["retimed_csv"]


def retimed_csv(src: str | Path, dst: str | Path,
                new_t_s: Callable[[int, float], float]) -> Path:
    """Copy a decoded-signal CSV with ``t_s`` of data row ``i`` (0-based) replaced by
    ``new_t_s(i, t_s)``: a log in another time unit, with a glitch or a gap.

    For tests and benchmarks of hostile time columns; the other cells are
    copied as text.
    """
    lines = Path(src).read_text(encoding="utf-8").splitlines()
    out = [lines[0]]
    for i, line in enumerate(lines[1:]):
        cells = line.split(",")
        cells[0] = repr(new_t_s(i, float(cells[0])))
        out.append(",".join(cells))
    path = Path(dst)
    path.write_text("\n".join(out) + "\n", encoding="utf-8")
    return path
