"""Where independent simulations run: here, a local process pool, or a Dask cluster.

``--executor local:N`` gives a :class:`concurrent.futures.ProcessPoolExecutor`
with N workers (``local`` alone: one per core); ``--executor dask://HOST:PORT``
connects to a Dask scheduler and uses its ``concurrent.futures`` interface
(needs the ``dask`` extra: ``pip install 'motoprofile[dask]'``); ``serial``
runs in this process. No home-made distribution: both are standard
executors with ``map``.

Imports the standard library and, lazily, dask.distributed.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from concurrent.futures import Executor, ProcessPoolExecutor
from contextlib import contextmanager

from replay.errors import ExecutorError

__all__ = ["ExecutorError", "open_executor"]


@contextmanager
def open_executor(spec: str) -> Iterator[Executor | None]:
    """The executor named by ``spec``; ``None`` for ``serial``. Closed on exit."""
    spec = spec.strip()
    if spec == "serial":
        yield None
        return
    if spec == "local" or spec.startswith("local:"):
        _, _, n = spec.partition(":")
        try:
            workers = int(n) if n else (os.cpu_count() or 1)
        except ValueError:
            raise ExecutorError(f"--executor {spec!r}: expected local:N with a whole N") from None
        if workers < 1:
            raise ExecutorError(f"--executor {spec!r}: N must be at least 1")
        with ProcessPoolExecutor(max_workers=workers) as pool:
            yield pool
        return
    if spec.startswith("dask://") or spec.startswith("tcp://"):
        try:
            from distributed import Client
        except ImportError:
            raise ExecutorError("a Dask executor needs dask.distributed: "
                                "pip install 'motoprofile[dask]'") from None
        address = "tcp://" + spec.split("://", 1)[1]
        try:
            client = Client(address, timeout="10s")
        except OSError as exc:
            raise ExecutorError(f"no Dask scheduler at {address}: {exc}") from None
        try:
            yield client.get_executor()
        finally:
            client.close()
        return
    raise ExecutorError(f"--executor {spec!r}: use serial, local[:N] or dask://HOST:PORT")
