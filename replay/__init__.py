"""motoprofile's replay layer: virtual tracks and speed profiles for simulation.

Imports :mod:`onboard` (ISO 8608, customer profile, vehicle model,
rainflow); talks to :mod:`fleet` over HTTP (:mod:`replay.fleet_client`) or
through its exported files, never its database.

Track rebuilding (thesis Sections 4.2.3-4.3.3), bottom to top; each module
imports only those above it in this list:

- :mod:`replay.errors`: ``ReplayError(OnboardError)`` and its subclasses.
- :mod:`replay.crg`: the OpenCRG reader (roads to ride, short tracks read back).
- :mod:`replay.road`: a track's road settings and streamed generator (Eq.
  4.4-4.8, built on the one ISO 8608 generator :mod:`onboard.simulation.road`:
  correct one-sided amplitude, chirp-z and FFT methods, classes joined without
  steps), lateral grid.
- :mod:`replay.trajectory`: symmetric trapezoid curves (Eq. 4.9-4.11),
  repair and report of bad curves, heading and position, GPS deviation.
- :mod:`replay.riders`: Table 4.5 riders and rider TOML files.
- :mod:`replay.speed`: speed limits, the forward-backward speed profile with
  the friction circle at both ends of every step, 10 Hz resampling.
- :mod:`replay.track`: a customer profile laid out as one track.
- :mod:`replay.opencrg`, :mod:`replay.opendrive`, :mod:`replay.speed_csv`:
  the exports of docs/architecture.md §4.12.
- :mod:`replay.plots` (matplotlib, optional), :mod:`replay.progress`.
- :mod:`replay.run`: ``replay track`` writing all files at once or none.
- :mod:`replay.loads`: the built-in reduced load model, damage-score matrices
  and their check against measured damage (Table 4.9).
- :mod:`replay.equivalent`: damage-equivalent segment selection (Chapter 3);
  :mod:`replay.short_track` lays the selection out as one road and rides it
  again; :mod:`replay.short_run` writes and verifies it for ``replay
  equivalent -o``.
- :mod:`replay.matrix_files`, :mod:`replay.track_loads`,
  :mod:`replay.equivalent_run`: what ``replay damage-matrix``, ``replay
  simulate`` and ``replay equivalent`` do, as functions (the commands and
  ``motoprofile demo`` call them).
- :mod:`replay.cli`: the ``motoprofile replay ...`` commands.

Numeric modules (road, trajectory, speed) are pure functions and frozen
dataclasses over numpy arrays; file writing lives in the export modules and
:mod:`replay.run` only.
"""

__all__: list[str] = []
