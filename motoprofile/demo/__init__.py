"""``motoprofile demo``: the whole mission on embedded defaults (see :mod:`motoprofile.demo.cli`).

- :mod:`motoprofile.demo.cli`: the ``demo`` command group (``register``, the
  parser, the six steps in order, what it prints);
- :mod:`motoprofile.demo.steps`: one function per step, each calling the
  library a user's command calls (no command lines, no argv lists).

Imports nothing here, so that importing a step does not build a parser.
"""

__all__: list[str] = []
