"""Tables out as Apache Parquet, for pandas and polars users (``--format parquet``).

Two tables are written as Parquet (``pyarrow``, the ``motoprofile[parquet]``
extra):

- :func:`seconds_table`: the per-second records of a classified log, one
  row per second, the columns of the log's ``seconds`` records (``class`` for
  the road class, missing values as nulls, every field of
  :class:`onboard.classified_log.SecondRecord`) and ``time_utc`` (the
  second's start, UTC, microseconds), with the log's identity (``log_id``,
  ``vehicle_id``, ``start_time``, ``schema``) in the file's key-value metadata.
- :func:`write_parquet_columns`: equal-length float columns (the loads of
  ``replay simulate``), float64, units in the column names as in the CSV.

``pandas.read_parquet(path)`` and ``polars.read_parquet(path)`` load either.
Files are written through a temporary file (:func:`onboard.outfiles.
atomic_output`): a reader never sees half a table.

Imports the standard library, numpy, :mod:`onboard.errors`,
:mod:`onboard.outfiles`, and pyarrow when writing.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from datetime import timedelta
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from onboard.errors import ConfigError, InputError
from onboard.outfiles import atomic_output

if TYPE_CHECKING:
    from onboard.classified_log import ClassifiedLog

__all__ = ["FORMATS", "pyarrow_or_error", "seconds_table", "write_parquet_columns",
           "write_seconds_parquet"]

#: The values of ``--format``.
FORMATS = ("csv", "parquet")


def pyarrow_or_error(what: str) -> Any:
    """The ``pyarrow`` module, or a ConfigError saying which extra to install."""
    try:
        import pyarrow
        import pyarrow.parquet  # the submodule is what writes
    except ImportError:
        raise ConfigError(f"{what} needs pyarrow; install it with pip install "
                          "'motoprofile[parquet]'") from None
    return pyarrow


def seconds_table(log: ClassifiedLog) -> Any:
    """The per-second records of ``log`` as a ``pyarrow.Table`` (module docstring)."""
    from onboard.classified_log import SecondRecord

    pa = pyarrow_or_error("--format parquet")
    names = [f.name for f in dataclasses.fields(SecondRecord)]
    columns: dict[str, Any] = {}
    starts = [log.start_time + timedelta(seconds=r.t_s) for r in log.seconds]
    columns["time_utc"] = pa.array(starts, type=pa.timestamp("us", tz="UTC"))
    for name in names:
        values = [getattr(r, name) for r in log.seconds]
        key = "class" if name == "road_class" else name
        if name in ("road_class", "reason"):
            columns[key] = pa.array(values, type=pa.string())
        else:
            columns[key] = pa.array([None if v is None or (isinstance(v, float) and np.isnan(v))
                                     else float(v) for v in values], type=pa.float64())
    meta = {"schema": "motoprofile.seconds/1", "log_id": log.log_id,
            "vehicle_id": log.vehicle_id,
            "start_time": log.start_time.isoformat().replace("+00:00", "Z"),
            "source_schema": "motoprofile.classified-log/1"}
    return pa.table(columns).replace_schema_metadata({k: str(v) for k, v in meta.items()})


def write_seconds_parquet(path: str | Path, log: ClassifiedLog) -> Path:
    """Write :func:`seconds_table` of ``log`` to ``path`` atomically."""
    table = seconds_table(log)
    return _write(path, table)


def write_parquet_columns(path: str | Path, columns: Mapping[str, np.ndarray],
                          metadata: Mapping[str, str] | None = None) -> Path:
    """Write equal-length 1-D arrays as float64 Parquet columns (names as given)."""
    pa = pyarrow_or_error("--format parquet")
    if not columns:
        raise InputError("no columns to write")
    arrays = {n: np.asarray(v, dtype=np.float64) for n, v in columns.items()}
    lengths = {a.size for a in arrays.values()}
    if len(lengths) != 1:
        raise InputError("columns differ in length")
    table = pa.table({n: pa.array(a) for n, a in arrays.items()})
    if metadata:
        table = table.replace_schema_metadata(dict(metadata))
    return _write(path, table)


def _write(path: str | Path, table: Any) -> Path:
    import pyarrow.parquet as pq

    p = Path(path)
    with atomic_output(p) as tmp:
        pq.write_table(table, tmp, compression="zstd")
    return p
