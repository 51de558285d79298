"""Read numeric CSV files into named columns.

A small, strict reader shared by every command that takes a CSV of time
series (decoded signals, load time functions). It keeps reading apart from
processing: it returns float64 arrays by column name and leaves physical
checks (units, monotonic time) to :mod:`onboard.signals`.

Imports only numpy, :mod:`onboard.errors` and :mod:`onboard.fileio`.
"""

from __future__ import annotations

import csv
import io
from collections.abc import Iterable
from pathlib import Path

import numpy as np

from onboard.errors import InputError, excerpt
from onboard.fileio import FileErrors, read_text

__all__ = ["read_csv_columns", "write_csv_columns"]

_CSV_FILE = FileErrors(InputError, unreadable="cannot read as a text CSV")


def read_csv_columns(
    path: str | Path,
    required: Iterable[str] = (),
    only: Iterable[str] | None = None,
) -> dict[str, np.ndarray]:
    """Read a CSV with a header row into float64 columns.

    Empty cells and the words ``nan``/``inf`` become NaN/inf (the caller
    decides what they mean); any other text that is not a number is an error
    naming the line and the column.

    Parameters
    ----------
    path:
        CSV file with one header row; comma separated.
    required:
        Column names that must be present.
    only:
        If given, read just these columns (those present) and ignore the
        others, which may then hold text (e.g. a class letter).

    Returns
    -------
    dict mapping column name to a 1-D float64 array (all the same length).

    Raises
    ------
    InputError
        The file is missing or not a regular file (a device such as
        ``/dev/zero``, a pipe, a folder), empty, has no data rows, lacks a
        required column, has ragged rows or a cell that is not a number.
        Messages quote file content only as a short excerpt.
    """
    p = Path(path)
    if p.exists() and not p.is_file():
        raise InputError(f"{p}: not a regular file (a folder, device or pipe); give a CSV file")
    text = read_text(p, _CSV_FILE, encoding="utf-8-sig")
    required = list(required)
    if only is not None:
        only = list(only)
        header0 = [h.strip() for h in text.partition("\n")[0].split(",")]
        missing = [c for c in required if c not in header0]
        if missing:
            raise InputError(f"{p}: missing column(s) {missing}; the header is "
                             f"{excerpt(','.join(header0))}")
        keep = [i for i, h in enumerate(header0) if h in only]
        lines = text.splitlines()
        text = "\n".join(",".join(cells[i] if i < len(cells) else "" for i in keep)
                         for cells in (line.split(",") for line in lines)) + "\n"
    fast = _read_fast(text)
    if fast is not None:
        header, data = fast
        missing = [c for c in required if c not in header]
        if missing:
            raise InputError(f"{p}: missing column(s) {missing}; the header is "
                             f"{excerpt(','.join(header))}")
        return {name: data[:, i].copy() for i, name in enumerate(header)}
    reader = csv.reader(io.StringIO(text))
    try:
        header = next(reader)
    except StopIteration:
        raise InputError(f"{p}: the file is empty; expected a header row") from None
    header = [h.strip() for h in header]
    if not any(header):
        raise InputError(f"{p}: the first line is blank; expected a header row")
    dupes = sorted({h for h in header if header.count(h) > 1})
    if dupes:
        raise InputError(f"{p}: duplicate column names {excerpt(', '.join(dupes))}")
    missing = [c for c in required if c not in header]
    if missing:
        raise InputError(
            f"{p}: missing column(s) {missing}; the header is {excerpt(','.join(header))}"
        )
    rows: list[list[float]] = []
    for lineno, row in enumerate(reader, start=2):
        if not row or all(not c.strip() for c in row):
            continue
        if len(row) != len(header):
            raise InputError(
                f"{p}, line {lineno}: {len(row)} cells, the header has {len(header)}"
                " (a truncated or ragged file?)"
            )
        values = []
        for name, cell in zip(header, row, strict=True):
            cell = cell.strip()
            if cell == "":
                values.append(float("nan"))
                continue
            try:
                values.append(float(cell))
            except ValueError:
                raise InputError(
                    f"{p}, line {lineno}, column {excerpt(name, 40)}: {excerpt(cell)} is not "
                    "a number"
                ) from None
        rows.append(values)
    if not rows:
        raise InputError(f"{p}: a header but no data rows")
    data = np.asarray(rows, dtype=np.float64)
    return {name: data[:, i].copy() for i, name in enumerate(header)}


def _read_fast(text: str) -> tuple[list[str], np.ndarray] | None:
    """numpy's C parser for the common, well-formed case; ``None`` means "use
    the strict reader", which finds and names whatever is wrong."""
    first, _, body = text.partition("\n")
    header = [h.strip() for h in first.split(",")]
    if not all(header) or len(set(header)) != len(header) or not body.strip():
        return None
    try:
        data = np.loadtxt(io.StringIO(body), delimiter=",", dtype=np.float64, ndmin=2)
    except ValueError:
        return None
    if data.shape[1] != len(header):
        return None
    return header, data


def write_csv_columns(path: str | Path, columns: dict[str, np.ndarray], fmt: str = "%.9g") -> None:
    """Write equal-length 1-D arrays as a CSV with a header row."""
    names = list(columns)
    if not names:
        raise InputError("no columns to write")
    arrays = [np.asarray(columns[n], dtype=np.float64) for n in names]
    n = len(arrays[0])
    if any(len(a) != n for a in arrays):
        raise InputError("columns differ in length")
    stacked = np.column_stack(arrays) if n else np.empty((0, len(names)))
    with open(path, "w", encoding="utf-8", newline="") as fh:
        np.savetxt(fh, stacked, delimiter=",", header=",".join(names), comments="", fmt=fmt)
