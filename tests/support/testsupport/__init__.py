"""Test support outside the packages: test-only oracles and inputs with a known answer.

Not part of the wheel (only ``onboard``, ``fleet``, ``replay`` and
``motoprofile`` are packaged). pytest puts ``tests/support`` on ``sys.path``
(``pythonpath`` in ``pyproject.toml``); the bench scripts do it with
``import _testsupport`` (``bench/_testsupport.py``).

- :mod:`testsupport.population_reference`: the per-customer, plain-Python
  specification of :mod:`fleet.population.sampling` (was
  ``fleet.population._reference``);
- :mod:`testsupport.synthetic_profiles`: synthetic customer profiles of any
  length (was ``replay.synthetic``);
- :mod:`testsupport.equivalent_enumeration`: the thesis' brute-force
  enumeration of damage-equivalent selections (was
  ``replay.equivalent.enumerate_selection``).
"""
