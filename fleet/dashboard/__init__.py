"""The fleet dashboard: static HTML, CSS and JavaScript that the service serves.

The files under ``static/`` are the whole dashboard: plain ES modules, no
framework, no CDN and no build step. The page holds no data; the script
asks the ``/v1`` API for everything with the analyst token the user types
in (kept in the browser's ``sessionStorage``). :func:`read_static` reads a
file through :mod:`importlib.resources`, so it works from a source checkout
and from an installed wheel (package-data ``fleet/dashboard/static/*``).
:mod:`fleet.api.dashboard` turns that into HTTP answers.

Imports the standard library and :mod:`fleet.errors`.
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib.resources import files
from importlib.resources.abc import Traversable

from fleet.errors import NotFound

__all__ = ["CONTENT_SECURITY_POLICY", "MEDIA_TYPES", "StaticFile", "read_static",
           "static_names"]

MEDIA_TYPES: dict[str, str] = {
    ".html": "text/html; charset=utf-8",
    ".js": "text/javascript; charset=utf-8",
    ".css": "text/css; charset=utf-8",
    ".svg": "image/svg+xml",
}
"""The suffixes that are served, and their ``Content-Type``; other files are not."""

CONTENT_SECURITY_POLICY = ("default-src 'self'; base-uri 'self'; form-action 'self'; "
                           "frame-ancestors 'none'; object-src 'none'")
"""Scripts, styles, images and fetches from this origin only; no inline script."""


@dataclass(frozen=True)
class StaticFile:
    """One file of the dashboard: its name, bytes and ``Content-Type``."""

    name: str
    content: bytes
    media_type: str


def _static_dir() -> Traversable:
    return files(__name__).joinpath("static")


def static_names() -> list[str]:
    """Names of the files that are served, sorted."""
    return sorted(p.name for p in _static_dir().iterdir()
                  if p.is_file() and _suffix(p.name) in MEDIA_TYPES)


def _suffix(name: str) -> str:
    dot = name.rfind(".")
    return name[dot:].lower() if dot > 0 else ""


def read_static(name: str) -> StaticFile:
    """The dashboard file ``name`` (a bare file name); :class:`NotFound` otherwise.

    Only names listed by :func:`static_names` are read, so no path a client
    sends can leave the package.
    """
    if name not in static_names():
        raise NotFound(f"the dashboard has no file {name!r}; open /dashboard/")
    content = _static_dir().joinpath(name).read_bytes()
    return StaticFile(name, content, MEDIA_TYPES[_suffix(name)])
