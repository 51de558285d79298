"""``motoprofile onboard rainflow``: four-point rainflow count of one CSV column.

``--matrix from-to|range-mean --bins N`` adds a rainflow matrix of the same
cycles (JSON, a CSV or a heat-map PNG with ``-o``).

Also holds the options and helpers that ``damage`` and ``events`` share
(counting options, reading a load column), so that the three commands speak
the same language. Heavy imports happen inside the functions.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import sys
from collections.abc import Iterator
from typing import Any

from onboard.outfiles import print_json

__all__ = [
    "about_column",
    "add_counting_options",
    "add_parser",
    "json_number",
    "matrix_document",
    "read_columns",
    "run",
    "write_matrix_csv",
]

_COUNTING_HELP = """\
how the count works:
  Turning points (peaks and valleys) of the load are counted with the
  four-point rainflow method (DIN 45667 / ISO 12110-2): of four successive
  turning points A, B, C, D, the pair B -> C is a closed cycle when B and C
  lie within the range of A and D (equal levels close). A plateau counts once,
  at its first sample. What never closes is the residue.

  Pseudo-damage d = sum n_i * L_i^beta on amplitudes L_i (half the range of
  each cycle), n_i = 1 per cycle, 0.5 per half cycle. Its unit is the load's
  unit to the power beta; it compares load histories, it is not a life.

residue handling (--residue):
  repeated  the residue is counted once more after itself and its closed
            cycles are added (DIN 45667 / ISO 12110-2; default)
  half      each step between residue points is half a cycle (ASTM E1049)
  none      closed cycles only
"""

_MATRIX_HELP = """\
rainflow matrix (--matrix, --bins N, -o FILE):
  The same cycles (closed cycles and the residue's by --residue; half cycles
  count 0.5) in N equal classes over the signal's range: from-to rows are the
  class of the starting level, columns of the end level, both from min to
  max of the column; range-mean rows are range classes from 0 to max - min,
  columns mean classes from min to max. A value v is in class j when
  edges[j] <= v < edges[j+1], the last class also holding max (numpy's
  histogram2d rule). The edges are in the output. -o F.png draws a heat map,
  -o F.csv writes one row per cell: row_lower,row_upper,col_lower,col_upper,
  cycles.
"""


def add_counting_options(p: argparse.ArgumentParser) -> None:
    """--residue, --beta, --hysteresis, --nan: the same in every durability command."""
    p.add_argument(
        "--residue",
        choices=("repeated", "half", "none"),
        default="repeated",
        help="residue handling (default: repeated, DIN 45667 / ISO 12110-2)",
    )
    p.add_argument(
        "--beta",
        type=float,
        default=5.0,
        metavar="B",
        help="damage exponent, the S-N slope (default: 5, typical for automotive parts)",
    )
    p.add_argument(
        "--hysteresis",
        type=float,
        default=0.0,
        metavar="H",
        help="ignore reversals of H or less, in the load's unit (default: 0, count all)",
    )
    p.add_argument(
        "--nan",
        choices=("raise", "omit"),
        default="raise",
        help="empty or NaN cells: stop with an error (raise, default) or leave them out "
        "(omit; indices still count every row)",
    )


def read_columns(path: str, required: list[str]) -> dict[str, Any]:
    """The CSV's columns as float64 arrays (errors name the file and column)."""
    from onboard.csvio import read_csv_columns

    return read_csv_columns(path, required=required)


@contextlib.contextmanager
def about_column(path: str, column: str) -> Iterator[None]:
    """Name the file and column in an InputError raised inside (NaN, empty, constant)."""
    from onboard.errors import InputError

    try:
        yield
    except InputError as exc:
        text = str(exc)
        for prefix in ("chunk: ", "signal: "):
            text = text.removeprefix(prefix)
        raise InputError(f"{path}: column {column}: {text}") from None


def json_number(x: float) -> float | None:
    """A float for JSON; NaN and infinity become null."""
    return float(x) if math.isfinite(x) else None


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Register ``rainflow``."""
    p = subparsers.add_parser(
        "rainflow",
        help="count rainflow cycles and pseudo-damage of one load column",
        description=(
            "Count the closed rainflow cycles of one column of a CSV file (four-point\n"
            "method, DIN 45667 / ISO 12110-2) and its pseudo-damage. Each cycle is\n"
            "reported with its starting and end level (from, to, in the column's unit)\n"
            "and the row indices of those turning points (i_from, i_to; 0 = first data\n"
            "row)."
        ),
        epilog=_COUNTING_HELP + "\n" + _MATRIX_HELP
        + "\nexample:\n  motoprofile onboard rainflow loads.csv --signal fz_front_n --json\n"
        "  motoprofile onboard rainflow loads.csv --signal fz_front_n --matrix from-to "
        "--bins 64 --json\n"
        "  motoprofile onboard rainflow loads.csv --signal fz_front_n --matrix range-mean "
        "--bins 64 -o rfm.png\n",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("input", metavar="INPUT.csv", help="CSV file with a header row")
    p.add_argument(
        "--signal",
        required=True,
        metavar="COLUMN",
        help="column to count, e.g. fz_front_n (a force in N)",
    )
    add_counting_options(p)
    p.add_argument(
        "--limit",
        type=int,
        default=20,
        metavar="N",
        help="cycles shown in the table (default: 20; --json always lists all)",
    )
    p.add_argument(
        "--matrix",
        choices=("from-to", "range-mean"),
        help="also a rainflow matrix of the cycles: from-to (start level x end level) or "
        "range-mean",
    )
    p.add_argument(
        "--bins",
        type=int,
        default=64,
        metavar="N",
        help="classes per matrix axis, equal over the signal's range (default: 64)",
    )
    p.add_argument(
        "-o",
        "--output",
        metavar="FILE",
        help="write the matrix: .png a heat map (needs matplotlib), .csv one row per cell",
    )
    p.add_argument(
        "--json",
        action="store_true",
        help='print one JSON document: {"cycles": [{"from", "to", "i_from", "i_to"}], '
        '"residue": [...], "damage", "beta", "residue_method"}; --matrix adds "matrix": '
        '{"kind", "edges", "counts"} (range-mean: "range_edges", "mean_edges")',
    )
    return p


def matrix_document(matrix: Any) -> dict[str, Any]:
    """The JSON shape of a rainflow matrix (the contract of ``--matrix``)."""
    if matrix.rows == "from":
        doc: dict[str, Any] = {"kind": "from-to", "edges": matrix.row_edges.tolist()}
    else:
        doc = {"kind": "range-mean", "range_edges": matrix.row_edges.tolist(),
               "mean_edges": matrix.col_edges.tolist()}
    doc["counts"] = matrix.counts.tolist()
    doc["total_cycles"] = float(matrix.counts.sum())
    return doc


def write_matrix_csv(path: str, matrix: Any) -> None:
    """One row per cell: row_lower,row_upper,col_lower,col_upper,cycles."""
    from pathlib import Path

    r, c = matrix.row_edges.tolist(), matrix.col_edges.tolist()
    counts = matrix.counts.tolist()
    lines = [f"{matrix.rows}_lower,{matrix.rows}_upper,{matrix.cols}_lower,"
             f"{matrix.cols}_upper,cycles"]
    for i in range(len(r) - 1):
        for j in range(len(c) - 1):
            lines.append(f"{r[i]!r},{r[i + 1]!r},{c[j]!r},{c[j + 1]!r},"
                         f"{counts[i][j]!r}")
    from onboard.outfiles import atomic_write_bytes

    atomic_write_bytes(Path(path), ("\n".join(lines) + "\n").encode("utf-8"))


def _matrix(args: argparse.Namespace, x: Any) -> Any:
    """The asked rainflow matrix of column ``x``, or None."""
    from onboard.durability import collect, signal_edges
    from onboard.errors import ConfigError

    if args.matrix is None:
        if args.output:
            raise ConfigError("-o writes a rainflow matrix: add --matrix from-to or range-mean")
        return None
    if args.bins < 1:
        raise ConfigError(f"--bins must be >= 1, not {args.bins}")
    if args.output and not args.output.lower().endswith((".png", ".csv")):
        raise ConfigError(f"-o {args.output}: give a .png (heat map) or .csv file")
    with about_column(args.input, args.signal):
        edges = signal_edges(x, args.bins, nan_policy=args.nan)
    ft = args.matrix == "from-to"
    res = collect(x, from_to=edges.levels if ft else None,
                  range_edges=None if ft else edges.ranges,
                  mean_edges=None if ft else edges.levels,
                  residue=args.residue, hysteresis=args.hysteresis, nan_policy=args.nan)
    got = res.from_to if ft else res.range_mean
    if got is None:
        raise RuntimeError("the collector made no matrix")  # a bug, not a user error
    if args.output:
        if args.output.lower().endswith(".png"):
            from onboard.durability import column_unit
            from onboard.outfiles import atomic_output
            from onboard.plots import plot_rainflow_matrix

            with atomic_output(args.output) as tmp:
                plot_rainflow_matrix(got, tmp, signal=args.signal,
                                     unit=column_unit(args.signal))
        else:
            write_matrix_csv(args.output, got)
    return got


def run(args: argparse.Namespace) -> int:
    """Count and print."""
    from onboard.durability import rainflow, rainflow_damage
    from onboard.outfiles import check_output

    if args.output:  # refused before any work, never onto the input
        check_output(args.output, "-o", [args.input])
    x = read_columns(args.input, [args.signal])[args.signal]
    with about_column(args.input, args.signal):
        result = rainflow(x, hysteresis=args.hysteresis, nan_policy=args.nan)
        dmg = rainflow_damage(result, beta=args.beta, residue=args.residue)
        matrix = _matrix(args, x)
    c = result.closed
    if args.json:
        doc = {
            "cycles": [
                {"from": f, "to": t, "i_from": i, "i_to": j}
                for f, t, i, j in zip(
                    c.from_value.tolist(),
                    c.to_value.tolist(),
                    c.from_index.tolist(),
                    c.to_index.tolist(),
                    strict=True,
                )
            ],
            "residue": result.residue.values.tolist(),
            "damage": dmg.damage,
            "beta": dmg.beta,
            "residue_method": dmg.residue_method,
        }
        if matrix is not None:
            doc["matrix"] = matrix_document(matrix)
        print_json(doc)
        return 0
    out = sys.stdout
    out.write(f"{args.input}: column {args.signal}, {result.n_samples} samples\n")
    out.write(f"closed cycles:   {len(c)}\n")
    out.write(f"residue points:  {len(result.residue)}\n")
    out.write(
        f"pseudo-damage:   {dmg.damage:.6g} ({args.signal} unit^{dmg.beta:g}; "
        f"beta {dmg.beta:g}, residue {dmg.residue_method}, {dmg.n_cycles:g} cycles)\n"
    )
    if len(c):
        shown = min(len(c), max(args.limit, 0))
        rng = c.range
        out.write(f"\n{'from':>14} {'to':>14} {'range':>14} {'i_from':>10} {'i_to':>10}\n")
        for k in range(shown):
            out.write(
                f"{c.from_value[k]:14.6g} {c.to_value[k]:14.6g} {rng[k]:14.6g} "
                f"{c.from_index[k]:10d} {c.to_index[k]:10d}\n"
            )
        if shown < len(c):
            out.write(f"... {len(c) - shown} more (--limit N or --json to see them)\n")
    if matrix is not None:
        out.write(f"\n{args.matrix} matrix: {matrix.counts.shape[0]} x {matrix.counts.shape[1]} "
                  f"classes, {matrix.counts.sum():g} cycles (residue {args.residue}), "
                  f"most in one cell {matrix.counts.max():g}\n")
        if args.output:
            out.write(f"wrote {args.output}\n")
    return 0
