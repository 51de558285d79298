"""Errors raised by :mod:`replay`.

Every error a user can cause derives from :class:`ReplayError`, itself an
:class:`onboard.errors.OnboardError`, so the ``motoprofile`` command prints
it as one line::

    OnboardError
     +-- ReplayError                anything replay refuses on purpose
          +-- TrackInputError       a customer profile that cannot become a track
          +-- RiderError            a rider (built-in name or TOML file) unknown or impossible
          +-- OutputError           an output folder that exists, or files that cannot be written
          +-- FleetRequestError     the fleet service could not be asked (network, status, token)
          +-- RideMismatchError     a classified log and a loads file that are not one ride
          +-- ExecutorError         an executor specification that cannot be used
          +-- EquivalentTrackError  a damage table or share that cannot give an equivalent track
          +-- ShortTrackError       a selection that cannot be laid out as a short track or ridden
          +-- LoadModelError        a load-model setting, road or speed profile it cannot simulate
          +-- TyreError             a tyre table that does not describe a tyre

The modules that raise the last five import them from here and name them
in their ``__all__`` too (``replay.equivalent.EquivalentTrackError`` is the
same class).

Messages say what was wrong and what to do. Nothing here knows of HTTP
status codes' meaning beyond the text or of the command line.
"""

from __future__ import annotations

from onboard.errors import OnboardError

__all__ = [
    "EquivalentTrackError",
    "ExecutorError",
    "FleetRequestError",
    "LoadModelError",
    "OutputError",
    "ReplayError",
    "RideMismatchError",
    "RiderError",
    "ShortTrackError",
    "TrackInputError",
    "TyreError",
]


class ReplayError(OnboardError):
    """Base class of every error raised on purpose by :mod:`replay`."""


class TrackInputError(ReplayError):
    """A customer profile (or its curves) cannot be turned into a track."""


class RiderError(ReplayError):
    """A rider is unknown, or its file is malformed or physically impossible."""


class OutputError(ReplayError):
    """The output directory exists and is not empty, or cannot be written."""


class FleetRequestError(ReplayError):
    """The fleet service refused a request or could not be reached.

    Not :class:`fleet.errors.FleetError`, which the service raises inside itself:
    this one is what its HTTP client makes of the answer.
    """


class RideMismatchError(ReplayError):
    """A classified log and a loads file (or a load model) that do not belong to one ride."""


class ExecutorError(ReplayError):
    """An executor specification that cannot be used."""


class EquivalentTrackError(ReplayError):
    """A damage table or share that cannot give a damage-equivalent track."""


class ShortTrackError(ReplayError):
    """A selection that cannot be laid out as a short track, or not ridden again."""


class LoadModelError(ReplayError):
    """A load-model setting, road or speed profile that cannot be simulated."""


class TyreError(ReplayError):
    """A tyre table that does not describe a tyre."""
