"""The ride simulator: ISO 8608 roads and synthetic rides with a known answer.

Modules (each imports only those above it, plus :mod:`onboard` modules
outside this package):

- :mod:`~onboard.simulation.road`: the one ISO 8608 road-profile generator
  (sine superposition, inverse FFT, classes along the road; thesis Section
  4.2.3). ``replay.road`` builds its tracks on it; :func:`piecewise_road`
  and :func:`stationary_road` make the simulator's roads.
- :mod:`~onboard.simulation.mismatch`: vehicles that differ from the
  classifier's, the model mismatches of the accuracy goals.
- :mod:`~onboard.simulation.ride`: :class:`Leg`, :func:`scenario_ride`,
  :func:`simulate_ride`: speeds, suspension travel and banking sampled like a
  CAN log, with the true class of every second; what
  :mod:`onboard.can.synth` plays as CAN frames and
  ``motoprofile onboard simulate`` sends on a bus.

Import from the modules; this package re-exports nothing.
"""
