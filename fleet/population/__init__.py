"""Monte Carlo customer population (thesis Section 5.5): personas -> customers -> scores.

Layers, each importing only those above it:

- :mod:`.personas` reads persona files (distributions per customer type);
- :mod:`.sampling` draws N customers with one seed and gives their expected
  histograms n_ij (pure numpy); its per-customer specification in plain
  Python is test support outside the package
  (``tests/support/testsupport/population_reference.py``);
- :mod:`.scores` scores them with damage matrices (Eq. 4.2, 5.6) in chunks;
- :mod:`.bootstrap` gives nearest-rank percentiles with bootstrap intervals;
- :mod:`.inputs` reads matrices (files or the fleet database) and the real
  fleet's customers (through :mod:`fleet.repositories` and the ranking's
  :func:`fleet.services.ranking.score_cells`);
- :mod:`.report` assembles the report (JSON document and terminal table),
  :mod:`.plot` draws it (matplotlib, optional).

The command is ``motoprofile fleet population`` (:mod:`fleet.cli.population`).
Imports numpy, scipy, :mod:`onboard` and :mod:`fleet` modules below the CLI.
"""

from __future__ import annotations

from fleet.population.bootstrap import QuantileEstimate, quantile_interval
from fleet.population.personas import Persona, PersonaSet, load_personas, parse_personas
from fleet.population.report import PopulationReport, build_report, report_json, report_table
from fleet.population.sampling import Population, draw_population, expected_histograms
from fleet.population.scores import PopulationScores, score_population

__all__ = [
    "Persona",
    "PersonaSet",
    "Population",
    "PopulationReport",
    "PopulationScores",
    "QuantileEstimate",
    "build_report",
    "draw_population",
    "expected_histograms",
    "load_personas",
    "parse_personas",
    "quantile_interval",
    "report_json",
    "report_table",
    "score_population",
]
