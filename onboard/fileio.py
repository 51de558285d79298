"""Read a user's whole file (text, bytes, TOML, JSON); its failures become the caller's error.

Every reader of a file a user names (a vehicle, a part, a signal map, a
damage matrix, a classified log, a customer profile, a CSV) had its own copy
of "read the file, turn a missing file and bad bytes into our error". They
differ on purpose in the error class and the words, so a reader describes
those once as a :class:`FileErrors` and calls :func:`read_text`,
:func:`read_bytes`, :func:`read_toml` or :func:`read_json`:

==========================  ====================================================
what happened               the error (``errors.error`` unless said otherwise)
==========================  ====================================================
no such file                ``<path>: no such <what>[; <hint>]``
a folder                    ``<path>: cannot read: a folder, not a <what>; ...``
no permission               ``<path>: cannot read: permission denied; ...``
other ``OSError``           ``<path>: <unreadable> (<os error>)``
not text in the encoding    as another ``OSError``, or with
                            ``undecodable_is_invalid`` as invalid content
invalid TOML / JSON         ``errors.invalid``: ``<path>: <invalid_message>
                            (<parser error>)[; <invalid_hint>]``
==========================  ====================================================

Each error is raised ``from None``: the message is the whole story (a CLI
prints it as one line). Reading apart from processing: these functions only
read and parse; what a document must hold is the caller's business.

Imports the standard library only (the caller passes its error classes).
"""

from __future__ import annotations

import json
import tomllib
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

__all__ = ["FileErrors", "read_bytes", "read_json", "read_text", "read_toml"]


@dataclass(frozen=True)
class FileErrors:
    """How a reader names its file and what it raises (see the module docstring).

    ``error`` is raised when the file cannot be read, ``invalid`` (default:
    ``error``) when its content does not parse. ``what`` names the file in
    messages (``"vehicle file"``, ``"signal map"``), ``hint`` says what to do
    when it is missing. ``unreadable`` starts the message of any other
    ``OSError`` (``"cannot read as a text CSV"``). ``undecodable_is_invalid``:
    text that is not in the file's encoding is invalid content (raised as
    ``invalid`` with ``invalid_message``), not an unreadable file.
    """

    error: type[Exception]
    what: str = "file"
    hint: str = ""
    unreadable: str = "cannot read"
    invalid: type[Exception] | None = None
    invalid_message: str = "not valid"
    invalid_hint: str = ""
    undecodable_is_invalid: bool = False

    def missing(self, path: Path) -> Exception:
        """The error for a file that is not there."""
        return self.error(f"{path}: no such {self.what}" + (f"; {self.hint}" if self.hint else ""))

    def unreadable_error(self, path: Path, exc: OSError | UnicodeDecodeError) -> Exception:
        """The error for a file that is there but cannot be read (or decoded)."""
        if isinstance(exc, IsADirectoryError):
            return self.error(f"{path}: cannot read: a folder, not a {self.what}; give the "
                              f"path of the {self.what} itself")
        if isinstance(exc, PermissionError):
            return self.error(f"{path}: cannot read: permission denied; make the {self.what} "
                              "readable for this user (chmod u+r) or give another one")
        return self.error(f"{path}: {self.unreadable} ({exc})")

    def invalid_error(self, path: Path, exc: Exception) -> Exception:
        """The error for content that does not parse (``exc`` is the parser's error)."""
        cls = self.invalid or self.error
        tail = f"; {self.invalid_hint}" if self.invalid_hint else ""
        return cls(f"{path}: {self.invalid_message} ({exc}){tail}")


def read_bytes(path: str | Path, errors: FileErrors) -> bytes:
    """The bytes of the file at ``path``; ``errors`` says what a failure raises."""
    p = Path(path)
    try:
        return p.read_bytes()
    except FileNotFoundError:
        raise errors.missing(p) from None
    except OSError as exc:
        raise errors.unreadable_error(p, exc) from None


def read_text(path: str | Path, errors: FileErrors, *, encoding: str = "utf-8") -> str:
    """The text of the file at ``path`` in ``encoding`` (``"utf-8-sig"`` drops a BOM)."""
    p = Path(path)
    try:
        return p.read_text(encoding=encoding)
    except FileNotFoundError:
        raise errors.missing(p) from None
    except UnicodeDecodeError as exc:
        if errors.undecodable_is_invalid:
            raise errors.invalid_error(p, exc) from None
        raise errors.unreadable_error(p, exc) from None
    except OSError as exc:
        raise errors.unreadable_error(p, exc) from None


def read_toml(path: str | Path, errors: FileErrors) -> dict[str, Any]:
    """The TOML document (UTF-8) at ``path`` as a dict."""
    p = Path(path)
    text = read_text(p, errors)
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise errors.invalid_error(p, exc) from None


def read_json(path: str | Path, errors: FileErrors, *,
              parse_constant: Callable[[str], Any] | None = None) -> Any:
    """The JSON document (UTF-8) at ``path``.

    ``parse_constant`` is :func:`json.loads`' hook for ``NaN`` and
    ``Infinity``; a ``ValueError`` it raises is invalid content like any
    syntax error.
    """
    p = Path(path)
    text = read_text(p, errors)
    try:
        return json.loads(text, parse_constant=parse_constant)
    except ValueError as exc:  # json.JSONDecodeError is one
        raise errors.invalid_error(p, exc) from None
