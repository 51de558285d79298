"""Damage-score matrices as files: what ``replay damage-matrix`` writes, for any caller.

:func:`write_matrix_files` writes every load's ``motoprofile.damage-matrix/1``
documents of a built :class:`~replay.loads.matrix.MatrixSet` (one per
statistic, and ``<load>.json`` again with the chosen one), :func:`plot_matrices`
their picture, :func:`matrix_summary` the one line that says what was
written. :func:`default_cache_dir` is where cells are cached when nobody says
(``$MOTOPROFILE_CACHE`` or ``~/.cache/motoprofile``). The ``replay
damage-matrix`` command and ``motoprofile demo`` both build and write through
these.

Imports the standard library, :mod:`onboard` (damage matrix files, speed
bins) and :mod:`replay.loads`; numpy and matplotlib (optional) inside the
functions.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from onboard.damage_matrix import write_damage_matrix

__all__ = ["STATISTICS", "default_cache_dir", "matrix_summary", "plot_matrices",
           "plot_path", "write_matrix_files"]

#: The statistics of a cell over the road seeds, one file each.
STATISTICS = ("median", "min", "max")


def default_cache_dir(cache: str | Path | None = None) -> Path:
    """The cell cache: ``cache``, else ``$MOTOPROFILE_CACHE``, else ``~/.cache/motoprofile``
    (with ``damage-cells`` below it)."""
    return Path(cache or os.environ.get("MOTOPROFILE_CACHE")
                or Path.home() / ".cache" / "motoprofile") / "damage-cells"


def write_matrix_files(out: Path, matrices: Mapping[str, Mapping[str, Any]],
                       statistic: str = "median") -> list[dict[str, str]]:
    """Write ``out/<load>.json`` (the ``statistic`` one) and ``out/<load>.<stat>.json``
    for every statistic of every load; returns what was written (path, load, statistic)."""
    out.mkdir(parents=True, exist_ok=True)
    files = []
    for load, by_stat in matrices.items():
        for name, stat in ((f"{load}.json", statistic), *(
                (f"{load}.{k}.json", k) for k in STATISTICS)):
            write_damage_matrix(out / name, by_stat[stat])
            files.append({"path": str(out / name), "load": load, "statistic": stat})
    return files


def plot_path(out: Path, kind: str) -> Path:
    """``out/matrices.png`` for the vertical kind, ``out/matrices-<kind>.png`` else."""
    return out / ("matrices.png" if kind == "vertical" else f"matrices-{kind}.png")


def plot_matrices(matrices: Mapping[str, Mapping[str, Any]], statistic: str, path: Path,
                  kind: str = "vertical") -> str | None:
    """Plot log10 d_ij of every load to ``path``; the path written, or None without
    matplotlib (the ``plot`` extra)."""
    try:
        _plot(matrices, statistic, path, kind)
    except ImportError:
        return None
    return str(path)


def matrix_summary(built: Any, out: Path, plot: str | None, kind: str) -> str:
    """One line on a written :class:`~replay.loads.matrix.MatrixSet`: loads, cells, how
    many are outside the service range (special, misuse) for the first load, where."""
    shown = f" and {plot}" if plot else " (no plot: pip install 'motoprofile[plot]')"
    first = next(iter(built.matrices))
    cats = built.counts(first)
    n_cells = sum(cats.values())
    limit = built.misuse_limits_n[first]
    above = f" above {limit:.0f} N" if limit != float("inf") else ""
    label = "" if kind == "vertical" else f"{kind} "
    return (f"{len(built.matrices)} loads x {n_cells} {label}cells ({n_cells - cats['service']} "
            f"cells outside the service range for {first}: {cats['special']} special, "
            f"{cats['misuse']} misuse{above}) -> {out}/<load>.json{shown}")


def _plot(matrices: Mapping[str, Mapping[str, Any]], statistic: str, path: Path,
          kind: str = "vertical") -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from onboard.histograms import SPEED_BINS_MPS

    fig, axes = plt.subplots(1, len(matrices), figsize=(4.2 * len(matrices), 3.8),
                             layout="constrained")
    for ax, (load, by_stat) in zip(np.atleast_1d(axes), matrices.items(), strict=True):
        m = by_stat[statistic]
        a = m.values_array()
        with np.errstate(divide="ignore"):
            im = ax.imshow(np.log10(a), origin="upper" if kind == "lateral" else "lower",
                           aspect="auto", cmap="magma")
        ax.set_xticks(range(12), [f"{v:.0f}" for v in SPEED_BINS_MPS], fontsize=7)
        labels = [str(r) if kind == "vertical" else f"{r:.3g}" for r in m.rows]
        ax.set_yticks(range(len(labels)), labels, fontsize=7)
        ax.set_ylabel({"vertical": "ISO 8608 class", "lateral": "curvature (1/m)",
                       "longitudinal": "acceleration (m/s^2)"}[kind])
        ax.set_xlabel("speed (m/s)")
        ax.set_title(f"{load}: log10 d_ij ({statistic})\nblank: outside service range",
                     fontsize=9)
        fig.colorbar(im, ax=ax)
    fig.savefig(path, dpi=100)
    plt.close(fig)
