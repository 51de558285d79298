"""The ``--executor`` specifications every command shares: ``serial``, ``local[:N]``,
``dask://HOST:PORT`` (or ``tcp://``).

:func:`local_workers` reads ``local[:N]``; :func:`dask_executor` connects to a
Dask scheduler and yields its ``concurrent.futures`` executor. Each caller
builds its own local pool (replay a plain process pool, the batch classifier
one that survives a killed worker) and passes the error class it raises
(both messages say what to do).

Imports the standard library and, lazily, dask.distributed.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from concurrent.futures import Executor
from contextlib import contextmanager

__all__ = ["USAGE", "dask_executor", "is_dask", "is_local", "local_workers"]

#: What an unknown specification is told.
USAGE = "use serial, local:N or dask://HOST:PORT"


def is_local(spec: str) -> bool:
    """``local`` or ``local:N``."""
    return spec == "local" or spec.startswith("local:")


def is_dask(spec: str) -> bool:
    """``dask://HOST:PORT`` or ``tcp://HOST:PORT``."""
    return spec.startswith(("dask://", "tcp://"))


def local_workers(spec: str, error: type[Exception]) -> int:
    """Workers of ``local[:N]``: N, or one per core for ``local`` alone."""
    n = spec.partition(":")[2]
    if n and not (n.isdigit() and int(n) >= 1):
        raise error(f"--executor {spec!r}: give local:N with N >= 1 workers (a whole N, "
                    "at least 1)")
    return int(n) if n else (os.cpu_count() or 1)


@contextmanager
def dask_executor(spec: str, error: type[Exception]) -> Iterator[Executor]:
    """The executor of the Dask scheduler ``spec`` names; the client is closed on exit."""
    try:
        from distributed import Client
    except ImportError:
        raise error(f"--executor {spec}: needs dask.distributed; install it with "
                    "pip install 'motoprofile[dask]'") from None
    address = "tcp://" + spec.split("://", 1)[1]
    try:
        client = Client(address, timeout="10s")
    except OSError as exc:
        raise error(f"--executor {spec}: no Dask scheduler answers at {address} ({exc}); "
                    "start one (dask scheduler) or use local:N") from None
    try:
        yield client.get_executor()
    finally:
        client.close()
