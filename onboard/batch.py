"""Classifying an archive of measurement files: inputs, executors, resumable state, summary.

``onboard classify DIR_OR_GLOB... -o OUTDIR`` classifies every file of an
archive on its own (the same logs as classifying each file alone), spread
over an executor: ``local:N`` (a process pool of N workers), ``dask://HOST:
PORT`` (a Dask cluster, the ``dask`` extra) or ``serial``. The parts:

- :func:`find_inputs`: files named, folders walked (every readable suffix,
  compressed too, in name order), globs expanded (``**`` recursive).
- :class:`BatchState`: ``OUTDIR/.motoprofile-batch.json``, written atomically
  every few seconds and at the end (with the hashes, by size and mtime, so a
  second run reads only new or changed files). A file is known by the sha256 of its content together
  with the digest of the settings that shape its logs
  (:func:`settings_digest`), so a renamed or moved file is still done, an
  edited one or one classified with another vehicle is not. A second run
  skips what is done (its outputs still there) and retries what failed.
- :func:`run_batch`: submits the files, takes results as they come, keeps
  going past broken files (their reasons are in the summary), and tries a
  file whose worker crashed once more, alone (not one refused for its
  content, which would fail the same way again); a pool whose worker was
  killed is replaced (:class:`RestartingPool`).
- :class:`Progress`: a progress line with files, hours of data and the time
  still to go, estimated from the bytes done so far.

Each worker holds one file's data at a time, so memory per worker is what
classifying that file alone takes.

Imports the standard library and :mod:`onboard` modules below it (errors,
outfiles); ``distributed`` lazily for a Dask executor.
"""

from __future__ import annotations

import glob
import hashlib
import json
import math
import os
import sys
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from concurrent.futures import Executor, Future, ProcessPoolExecutor
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, TextIO

from onboard.errors import ConfigError, InputError, OnboardError
from onboard.executors import USAGE, dask_executor, is_dask, is_local, local_workers
from onboard.outfiles import atomic_write_bytes

__all__ = [
    "STATE_FILE",
    "BatchItem",
    "BatchOutcome",
    "BatchState",
    "Progress",
    "RestartingPool",
    "content_hash",
    "find_inputs",
    "input_stat",
    "open_executor",
    "peak_rss_mib",
    "recording_files",
    "run_batch",
    "settings_digest",
    "summary_table",
]

STATE_FILE = ".motoprofile-batch.json"
STATE_SCHEMA = "motoprofile.batch-state/1"
#: Suffixes a folder walk picks up (each also with a compression suffix).
LOG_SUFFIXES = (".asc", ".blf", ".log", ".trc", ".csv", ".mf4", ".mcap")
_COMPRESSED = ("", ".gz", ".bz2", ".xz", ".zst")


def _readable(path: Path) -> bool:
    name = path.name.lower()
    return any(name.endswith(s + c) for s in LOG_SUFFIXES for c in _COMPRESSED)


def find_inputs(patterns: Sequence[str]) -> tuple[list[Path], Path]:
    """The files of ``patterns`` (files, folders walked recursively, globs) in order,
    without repeats, and their common folder (outputs mirror the paths below it).
    A file named is taken as it is; folders and globs give the files with a log
    suffix (:data:`LOG_SUFFIXES`, also compressed), hidden files left out, and
    the folder of the ``.mcap`` files they find (a recording, read as one).

    Raises :class:`InputError` for a pattern that matches nothing.
    """
    found: dict[Path, None] = {}
    named: set[Path] = set()
    for pattern in patterns:
        p = Path(pattern)
        if p.is_file():
            found[p.resolve()] = None
            named.add(p.resolve())
        elif p.is_dir():
            for f in sorted(p.rglob("*")):
                if f.is_file() and _readable(f) and not f.name.startswith("."):
                    found[f.resolve()] = None
        else:
            hits = sorted(Path(h) for h in glob.glob(pattern, recursive=True))
            if not any(h.is_file() for h in hits):
                raise InputError(f"{pattern}: no such file or folder, and as a pattern it "
                                 "matches no file")
            files = [h for h in hits if h.is_file() and _readable(h)]
            for h in files:
                found[h.resolve()] = None
    files = _recordings(list(found), named)
    if not files:
        raise InputError(f"{' '.join(patterns)}: no readable log files (suffixes "
                         f"{' '.join(LOG_SUFFIXES)}, also compressed) found")
    root = Path(os.path.commonpath([str(f.parent) for f in files]))
    return files, root


def _recordings(files: list[Path], named: set[Path]) -> list[Path]:
    """The files with the ``.mcap`` files that a folder walk or a glob found replaced by
    their folder: ``onboard run`` records a ride into several files that it rotates,
    and a folder of them is one recording (as ``onboard classify FOLDER`` reads it)."""
    out: dict[Path, None] = {}
    for f in files:
        if f.suffix.lower() == ".mcap" and f not in named:
            out[f.parent] = None
        else:
            out[f] = None
    return list(out)


def recording_files(path: Path) -> list[Path]:
    """The files of one batch input: the file itself, or a recording folder's .mcap files
    in name order."""
    if path.is_dir():
        return sorted(f for f in path.glob("*.mcap") if not f.name.startswith("."))
    return [path]


def content_hash(path: Path) -> str:
    """sha256 of the file's bytes (as stored: a compressed file by its compressed bytes);
    of a recording folder, of its .mcap files' names and bytes."""
    h = hashlib.sha256()
    for f in recording_files(path):
        if path.is_dir():
            h.update(f.name.encode() + b"\0")
        with open(f, "rb") as fh:
            while block := fh.read(1 << 20):
                h.update(block)
    return h.hexdigest()


def input_stat(path: Path) -> tuple[int, int]:
    """(bytes, latest mtime in ns) of a batch input (a recording folder: of its files)."""
    stats = [f.stat() for f in recording_files(path)]
    return sum(st.st_size for st in stats), max((st.st_mtime_ns for st in stats), default=0)


def settings_digest(settings: dict[str, Any], files: Iterable[str | Path] = ()) -> str:
    """Digest of what shapes a log besides its input: options and the files they name
    (vehicle, DBC, signal map), by content."""
    h = hashlib.sha256(json.dumps(settings, sort_keys=True, default=str).encode())
    for f in files:
        h.update(content_hash(Path(f)).encode())
    return h.hexdigest()[:16]


@dataclass(frozen=True)
class BatchItem:
    """One file of the batch: where it is, its key, where its log goes."""

    path: Path
    key: str
    output: Path
    size_bytes: int


@dataclass
class BatchOutcome:
    """What became of one file (as kept in the state file)."""

    source: str
    status: str  # "done" | "failed"
    outputs: list[str] = field(default_factory=list)
    reason: str = ""
    rides: int = 0
    duration_s: float = 0.0
    distance_m: float = 0.0
    rejected_frames: int = 0
    notes: list[str] = field(default_factory=list)
    attempts: int = 1
    seconds_taken: float = 0.0
    #: CPU time the worker spent on it (s).
    cpu_s: float = 0.0
    #: Peak resident memory of the process that classified it, so far (MiB).
    peak_rss_mib: float = 0.0


class BatchState:
    """The resumable state of a batch in ``OUTDIR/.motoprofile-batch.json``.

    Besides each file's outcome (by key) it keeps the sha256 of every file it
    hashed with the size and modification time it had then, so that a second
    run over a large archive does not read every file again only to skip it:
    a file whose size or mtime changed is hashed anew (:meth:`file_hash`).

    The file is rewritten after an outcome at most every ``save_every_s``
    (the whole state each time: thousands of files would otherwise write it
    thousands of times), and by :func:`run_batch` at the end; a run killed in
    between classifies the last few files again, nothing worse (their
    outputs are written atomically).
    """

    def __init__(self, outdir: Path, save_every_s: float = 2.0) -> None:
        self.path = outdir / STATE_FILE
        self.items: dict[str, BatchOutcome] = {}
        self.hashes: dict[str, list[Any]] = {}
        self._dirty = False
        self.save_every_s = save_every_s
        self._saved_at = -math.inf
        if self.path.is_file():
            try:
                doc = json.loads(self.path.read_text(encoding="utf-8"))
            except (OSError, ValueError) as exc:
                raise InputError(f"{self.path}: the batch state is unreadable ({exc}); delete "
                                 "it to classify everything again") from None
            if doc.get("schema") != STATE_SCHEMA:
                raise InputError(f"{self.path}: schema {doc.get('schema')!r} is not "
                                 f"{STATE_SCHEMA!r}; delete it to start afresh")
            try:
                self.items = {k: BatchOutcome(**v) for k, v in doc.get("files", {}).items()}
                self.hashes = {str(k): list(v) for k, v in doc.get("hashes", {}).items()}
            except (TypeError, AttributeError) as exc:
                raise InputError(f"{self.path}: the batch state is damaged ({exc}); delete "
                                 "it to classify everything again") from None

    def file_hash(self, path: Path) -> str:
        """:func:`content_hash` of ``path``, from the state when its size and mtime are
        those it had when it was hashed."""
        size, mtime_ns = input_stat(path)
        known = self.hashes.get(str(path))
        if known is not None and known[:2] == [size, mtime_ns]:
            return str(known[2])
        digest = content_hash(path)
        self.hashes[str(path)] = [size, mtime_ns, digest]
        self._dirty = True
        return digest

    def save(self) -> None:
        """Write the state (atomically)."""
        doc = {"schema": STATE_SCHEMA, "files": {k: asdict(v) for k, v in self.items.items()},
               "hashes": self.hashes}
        atomic_write_bytes(self.path, (json.dumps(doc, indent=1) + "\n").encode())
        self._dirty = False
        self._saved_at = time.monotonic()

    def save_if_changed(self) -> None:
        """Write the state if something was added since it was last written."""
        if self._dirty:
            self.save()

    def done(self, key: str) -> BatchOutcome | None:
        """The outcome of a file done before whose outputs are all still there."""
        got = self.items.get(key)
        if got is None or got.status != "done":
            return None
        return got if all(Path(o).is_file() for o in got.outputs) else None

    def record(self, key: str, outcome: BatchOutcome) -> None:
        before = self.items.get(key)
        if before is not None and outcome.status == "failed":
            outcome.attempts = before.attempts + outcome.attempts
        self.items[key] = outcome
        self._dirty = True
        if time.monotonic() - self._saved_at >= self.save_every_s:
            self.save()


@contextmanager
def open_executor(spec: str, preload: Sequence[str] = ()) -> Iterator[Executor | None]:
    """``serial`` (None: in this process), ``local[:N]`` (a process pool of N, default one
    per core) or ``dask://HOST:PORT`` (a Dask cluster's executor); closed on exit.

    ``preload``: modules the pool's fork server imports once, so that each
    worker starts with them instead of importing them itself.
    """
    spec = spec.strip()
    if spec == "serial":
        yield None
        return
    if is_local(spec):
        pool = RestartingPool(local_workers(spec, ConfigError), preload)
        try:
            yield pool
        finally:
            pool.shutdown()
        return
    if is_dask(spec):
        with dask_executor(spec, ConfigError) as executor:
            yield executor
        return
    raise ConfigError(f"--executor {spec!r}: {USAGE}")


class RestartingPool(Executor):
    """A process pool that starts afresh when a worker died (killed for memory, a crash
    in a C extension): the pool python gives is broken for good after that, here the
    next :meth:`submit` gets a new one, so the batch retries the files and goes on.

    Workers come from a fork server (``preload``: modules it imports once), so
    they are never forked from a process that runs threads (the uploader).
    """

    def __init__(self, workers: int, preload: Sequence[str] = ()) -> None:
        import multiprocessing

        self.workers = workers
        self._context = multiprocessing.get_context("forkserver")
        self._context.set_forkserver_preload(list(preload))
        self._pool = self._new()
        self.restarts = 0

    def _new(self) -> ProcessPoolExecutor:
        return ProcessPoolExecutor(max_workers=self.workers, mp_context=self._context)

    def submit(self, fn: Callable[..., Any], /, *args: Any, **kwargs: Any) -> Future[Any]:
        from concurrent.futures.process import BrokenProcessPool

        try:
            return self._pool.submit(fn, *args, **kwargs)
        except BrokenProcessPool:
            self._pool.shutdown(wait=False, cancel_futures=True)
            self._pool = self._new()
            self.restarts += 1
            return self._pool.submit(fn, *args, **kwargs)

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        self._pool.shutdown(wait=wait, cancel_futures=cancel_futures)


class Progress:
    """A progress line on ``stream``: files, hours of data, time still to go.

    The estimate divides the bytes left by the rate of bytes done so far
    (files differ in size, bytes are what takes time). On a terminal the line
    is redrawn; elsewhere it is printed at every tenth of the work.
    """

    def __init__(self, total_files: int, total_bytes: int, stream: TextIO | None = None,
                 clock: Callable[[], float] = time.monotonic, enabled: bool = True) -> None:
        self.total_files = total_files
        self.total_bytes = max(total_bytes, 1)
        self.stream = stream or sys.stderr
        self.clock = clock
        self.enabled = enabled
        self.t0 = clock()
        self.files = 0
        self.bytes = 0
        self.hours = 0.0
        self.failed = 0
        self._tty = self.stream.isatty()
        self._last_tenth = -1

    def eta_s(self) -> float | None:
        """Seconds still to go (None before the first file is done)."""
        elapsed = self.clock() - self.t0
        if not self.bytes or elapsed <= 0:
            return None
        return (self.total_bytes - self.bytes) / (self.bytes / elapsed)

    def line(self) -> str:
        width = 24
        filled = int(width * self.bytes / self.total_bytes)
        eta = self.eta_s()
        left = "?" if eta is None else _duration(eta)
        fail = f", {self.failed} failed" if self.failed else ""
        return (f"[{'#' * filled}{'.' * (width - filled)}] {self.files}/{self.total_files} "
                f"files, {self.hours:.1f} h of data{fail}, {left} left")

    def advance(self, size_bytes: int, hours: float, failed: bool) -> None:
        self.files += 1
        self.bytes += size_bytes
        self.hours += hours
        self.failed += int(failed)
        if not self.enabled:
            return
        if self._tty:
            self.stream.write("\r" + self.line() + "\x1b[K")
        else:
            tenth = int(10 * self.bytes / self.total_bytes)
            if tenth == self._last_tenth and self.files < self.total_files:
                return
            self._last_tenth = tenth
            self.stream.write(self.line() + "\n")
        self.stream.flush()

    def close(self) -> None:
        if self.enabled and self._tty:
            self.stream.write("\n")
            self.stream.flush()


def _duration(seconds: float) -> str:
    if seconds < 90:
        return f"{seconds:.0f} s"
    if seconds < 5400:
        return f"{seconds / 60:.0f} min"
    return f"{seconds / 3600:.1f} h"


def run_batch(items: Sequence[BatchItem], work: Callable[[BatchItem], BatchOutcome],
              executor: Executor | None, state: BatchState,
              on_done: Callable[[BatchItem, BatchOutcome], None] = lambda _i, _o: None,
              max_in_flight: int = 8) -> dict[str, BatchOutcome]:
    """Run ``work`` on every item (on ``executor``; None: here), recording each outcome.

    ``work`` returns a failed :class:`BatchOutcome` for a file refused for its
    content. Anything it raises (a bug, a worker killed for memory: then every
    file in flight on that pool fails alike) sends the file to be tried once
    more *alone*, with nothing else in flight, so that the file that kills its
    worker is the one listed as failed (with the exception) and the others are
    done. At most ``max_in_flight`` files are submitted at a time.
    """
    try:
        return _run(items, work, executor, state, on_done, max(1, max_in_flight))
    finally:
        state.save_if_changed()


def _run(items: Sequence[BatchItem], work: Callable[[BatchItem], BatchOutcome],
         executor: Executor | None, state: BatchState,
         on_done: Callable[[BatchItem, BatchOutcome], None],
         max_in_flight: int) -> dict[str, BatchOutcome]:
    from collections import deque
    from concurrent.futures import FIRST_COMPLETED, wait

    results: dict[str, BatchOutcome] = {}

    def finish(item: BatchItem, outcome: BatchOutcome) -> None:
        state.record(item.key, outcome)
        results[item.key] = outcome
        on_done(item, outcome)

    def failed(item: BatchItem, exc: BaseException) -> None:
        finish(item, BatchOutcome(str(item.path), "failed", attempts=2,
                                  reason=f"the worker failed: {type(exc).__name__}: "
                                         f"{str(exc)[:200]}"))

    if executor is None:
        for item in items:
            for attempt in (1, 2):
                try:
                    finish(item, work(item))
                    break
                except Exception as exc:  # a bug in this file's path: retried, then listed
                    if attempt == 2:
                        failed(item, exc)
        return results
    todo = deque(items)
    again: deque[BatchItem] = deque()  # failed once: tried again alone
    in_flight: dict[Future[BatchOutcome], tuple[BatchItem, bool]] = {}
    while todo or again or in_flight:
        if again:
            if not in_flight:
                item = again.popleft()
                try:
                    in_flight[executor.submit(work, item)] = (item, True)
                except RuntimeError as exc:  # an executor that takes no more work
                    failed(item, exc)
                    continue
        else:
            while todo and len(in_flight) < max_in_flight:
                item = todo.popleft()
                try:
                    in_flight[executor.submit(work, item)] = (item, False)
                except RuntimeError:
                    again.append(item)
                    break
        if not in_flight:
            continue
        done, _ = wait(list(in_flight), return_when=FIRST_COMPLETED)
        for fut in done:
            item, alone = in_flight.pop(fut)
            try:
                finish(item, fut.result())
            except Exception as exc:  # BrokenProcessPool, a killed Dask worker, a bug
                if alone:
                    failed(item, exc)
                else:
                    again.append(item)
    return results


def summary_table(outcomes: Sequence[BatchOutcome], skipped: int) -> list[str]:
    """The lines of the batch summary: totals, then every failure with its reason."""
    done = [o for o in outcomes if o.status == "done"]
    failed = [o for o in outcomes if o.status == "failed"]
    hours = sum(o.duration_s for o in done) / 3600
    km = sum(o.distance_m for o in done) / 1000
    rejected = sum(o.rejected_frames for o in done)
    rows = [("files classified", f"{len(done)}"), ("files already done (skipped)", f"{skipped}"),
            ("files failed", f"{len(failed)}"), ("rides", f"{sum(o.rides for o in done)}"),
            ("hours", f"{hours:.2f}"), ("km", f"{km:.1f}"), ("rejected frames", f"{rejected}")]
    w = max(len(k) for k, _ in rows)
    lines = [f"{k:<{w}}  {v:>10}" for k, v in rows]
    for o in failed:
        lines.append(f"failed: {o.source}: {o.reason}")
    return lines


def peak_rss_mib() -> float:
    """This process's peak resident memory so far, MiB (Linux: ``ru_maxrss`` in KiB)."""
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def classify_error(exc: BaseException) -> str:
    """The one-line reason of a refused file (an :class:`OnboardError`'s message)."""
    return str(exc) if isinstance(exc, OnboardError) else f"{type(exc).__name__}: {exc}"
