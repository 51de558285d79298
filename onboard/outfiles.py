"""What the commands write: files checked before any work and written atomically, JSON on stdout.

:func:`check_output` refuses, with one line saying what to do, an output
that names a folder, lies in a folder that does not exist, or is one of the
command's inputs (an input is never overwritten) or another of its outputs.
Commands call it for every output before they read or compute anything, so
a mistyped ``-o`` costs nothing.

:func:`atomic_write_bytes` and :func:`atomic_output` write through a
temporary file in the same folder (hidden: ``.<name>.<random>.part<suffixes>``),
fsync it, rename it over the target and fsync the folder: a reader, or a
run that is interrupted, sees either the whole old file or the whole new
one, never half a file. :func:`atomic_output` hands the temporary path to
writers that insist on opening the file themselves (python-can's loggers
choose their format by the suffix, which the temporary name keeps;
matplotlib's ``savefig``).

:func:`print_json` is how every command of every package (``onboard``,
``fleet``, ``replay``) prints a JSON document on stdout, so that scripts read
one shape (docs/architecture.md §5 "Exact shapes that scripts rely on"):
indented, no NaN, one trailing newline. It lives here, below the command
layer, because the command modules of three packages share it.

Imports only the standard library and :mod:`onboard.errors`.
"""

from __future__ import annotations

import json
import os
import sys
import tempfile
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from onboard.errors import ConfigError, OutputError

__all__ = ["atomic_output", "atomic_write_bytes", "check_output", "numbered_path", "print_json"]


def check_output(path: str | Path, option: str, inputs: Iterable[str | Path] = (),
                 others: Iterable[tuple[str, str | Path | None]] = ()) -> Path:
    """``path`` as a :class:`Path` if a command may write it, else :class:`ConfigError`.

    ``option``: how the user gave it (``"-o"``), for the message; ``inputs``:
    the files the command reads; ``others``: ``(option, path)`` of the
    command's other outputs (``None`` paths are ignored).
    """
    p = Path(path)
    if p.is_dir():
        raise ConfigError(f"{option} {p}: is a folder; give a file name in it, "
                          f"e.g. {option} {p / ('out' + (p.suffix or '.json'))}")
    parent = p.parent
    if not parent.is_dir():
        what = "is not a folder" if parent.exists() else "does not exist"
        raise ConfigError(f"{option} {p}: the folder {parent} {what}; create it first "
                          f"(mkdir -p {parent}) or write elsewhere")
    for src in inputs:
        if _same(p, Path(src)):
            raise ConfigError(f"{option} {p}: is the input {src}, which is never overwritten; "
                              "choose another output name")
    for other_option, other in others:
        if other is not None and _same(p, Path(other)):
            raise ConfigError(f"{option} {p}: is also given to {other_option}; "
                              "give each output its own name")
    return p


def _same(a: Path, b: Path) -> bool:
    try:
        if a.exists() and b.exists():
            return os.path.samefile(a, b)
    except OSError:
        pass
    return a.resolve() == b.resolve()


def numbered_path(path: str | Path, k: int, label: str = "ride") -> Path:
    """``OUT.json`` -> ``OUT.<label>-<k>.json``: the k-th of several outputs for one ``-o``."""
    p = Path(path)
    return p.with_name(f"{p.stem}.{label}-{k}{p.suffix}")


def _fsync_folder(folder: Path) -> None:
    fd = os.open(folder, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


@contextmanager
def atomic_output(path: str | Path) -> Iterator[Path]:
    """A temporary path beside ``path``; renamed onto ``path`` when the block succeeds.

    The writer inside the block opens the temporary path itself and must
    have closed it when the block ends. On an exception the temporary file
    is removed and ``path`` is left as it was. An ``OSError`` (full disk, no
    permission) becomes an :class:`onboard.errors.OutputError` naming ``path``
    (still an ``OSError``).
    """
    p = Path(path)
    # Every suffix is kept (".blf.gz"): writers choose the format by them.
    suffixes = "".join(p.suffixes)
    base = p.name[:len(p.name) - len(suffixes)] if suffixes else p.name
    try:
        fd, tmp_name = tempfile.mkstemp(prefix=f".{base}.", suffix=f".part{suffixes}",
                                        dir=p.parent)
    except OSError as exc:
        raise OutputError(f"cannot write {p}: {exc.strerror or exc}") from None
    os.close(fd)
    tmp = Path(tmp_name)
    try:
        yield tmp
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp, p)
    except BaseException as exc:
        tmp.unlink(missing_ok=True)
        if isinstance(exc, OSError) and not isinstance(exc, OutputError):
            raise OutputError(f"cannot write {p}: {exc.strerror or exc}") from None
        raise
    _fsync_folder(p.parent)


def atomic_write_bytes(path: str | Path, data: bytes, make_parents: bool = False) -> None:
    """Write ``data`` to ``path`` so that it is either complete or absent after a crash.

    ``make_parents``: create missing folders first (a spool does; commands
    refuse a missing folder with :func:`check_output` instead).
    """
    p = Path(path)
    if make_parents:
        p.parent.mkdir(parents=True, exist_ok=True)
    with atomic_output(p) as tmp:
        with open(tmp, "wb") as fh:
            fh.write(data)


def print_json(doc: Any) -> None:
    """One JSON document on stdout, nothing else (a NaN raises :class:`ValueError`)."""
    json.dump(doc, sys.stdout, indent=2, allow_nan=False)
    sys.stdout.write("\n")
