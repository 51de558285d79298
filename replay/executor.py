"""Where independent simulations run: here, a local process pool, or a Dask cluster.

``--executor local:N`` gives a :class:`concurrent.futures.ProcessPoolExecutor`
with N workers (``local`` alone: one per core); ``--executor dask://HOST:PORT``
connects to a Dask scheduler and uses its ``concurrent.futures`` interface
(needs the ``dask`` extra: ``pip install 'motoprofile[dask]'``); ``serial``
runs in this process. No home-made distribution: both are standard
executors with ``map``.

Imports the standard library and :mod:`onboard.executors` (the specifications,
shared with the batch classifier; it imports dask.distributed lazily).
"""

from __future__ import annotations

from collections.abc import Iterator
from concurrent.futures import Executor, ProcessPoolExecutor
from contextlib import contextmanager

from onboard.executors import USAGE, dask_executor, is_dask, is_local, local_workers
from replay.errors import ExecutorError

__all__ = ["ExecutorError", "open_executor"]


@contextmanager
def open_executor(spec: str) -> Iterator[Executor | None]:
    """The executor named by ``spec``; ``None`` for ``serial``. Closed on exit."""
    spec = spec.strip()
    if spec == "serial":
        yield None
        return
    if is_local(spec):
        with ProcessPoolExecutor(max_workers=local_workers(spec, ExecutorError)) as pool:
            yield pool
        return
    if is_dask(spec):
        with dask_executor(spec, ExecutorError) as executor:
            yield executor
        return
    raise ExecutorError(f"--executor {spec!r}: {USAGE}")
