"""Durability core: rainflow, pseudo-damage, damage ratio, special events.

What it does (thesis chapter and equation numbers):

- :func:`turning_points`: peaks and valleys with plateaus, a NaN policy and
  an optional hysteresis gate.
- :class:`FourPointCounter` / :func:`rainflow`: four-point rainflow counting
  (DIN 45667 / ISO 12110-2; the thesis credits Clormann and Seeger, whose HCM
  is a different method), streaming in chunks of any size with the same
  result as for the whole signal; closed cycles with sample indices and the
  residue. Residue handling: ``"repeated"`` (default, DIN 45667 / ISO
  12110-2), ``"half"`` (ASTM E1049) or ``"none"``.
- :func:`pseudo_damage` / :func:`damage`: ``d = sum n_i L_i**beta`` on
  amplitudes (Eq. 2.4, 3.1, 4.1; beta = 5); :class:`DamageCounter` streams it
  in constant memory; damage-equivalent amplitude and cycle number
  (Eq. 3.2, 3.3); rainflow matrices (from-to, range-mean).
- :func:`cumulative_damage`: continuous damage per sample (Section 2.4.3);
  :func:`damage_window`: the 2.5 %-97.5 % event window;
  :func:`damage_ratio_windows`: damage per distance ``r_e`` (Eq. 2.5).
- :func:`find_events`: special and misuse events (Section 2.2.1);
  :func:`design_factor` (Eq. 2.1-2.3), :func:`simulation_accuracy` (Eq. 2.7).
- :class:`SNCurve` / :func:`miner_damage`: a part's S-N curve and
  Palmgren-Miner damage (elementary, original, Haibach) with the FKM
  mean-stress transformation; :func:`load_part` reads a part file,
  :func:`extrapolate_life` gives the damage at a target distance and the life.
- :class:`CycleCollector` / :func:`collect`: rainflow matrices, Miner damage
  and pseudo-damage in one streaming pass without keeping the cycles.
- :class:`CrossingCounter` / :func:`level_crossings`: level crossings
  (DIN 45667), streaming.
- :func:`load_spectrum`: the cumulative amplitude spectrum (Kollektiv) and its
  damage-equivalent constant amplitude (Eq. 3.3).

Numbers: loads in any unit (the signal's), damage in (load unit)**beta,
``r_e`` in (load unit)**beta per metre, times in s, distances in m.

The counting kernel is compiled C (``_fourpoint.c``, built at install) with a
pure-Python twin (``_reference.py``) that gives identical results where no
compiler was available; :data:`KERNEL` says which one runs.

Layering: this package is part of ``onboard`` (the base layer) and imports
only numpy, :mod:`onboard.errors` and :mod:`onboard.fileio` (part files);
``fleet`` and ``replay`` build on it.
"""

from onboard.durability._kernel import KERNEL
from onboard.durability._signal import NanPolicy
from onboard.durability.collect import Collected, CycleCollector, MatrixEdges, collect, signal_edges
from onboard.durability.continuous import (
    DamageWindow,
    cumulative_damage,
    cumulative_damage_of,
    damage_window,
)
from onboard.durability.crossings import (
    CrossingCounter,
    LevelCrossings,
    crossing_levels,
    level_crossings,
)
from onboard.durability.cycles import Cycles, TurningPoints
from onboard.durability.damage import (
    DamageCounter,
    DamageResult,
    cycle_damage,
    damage,
    damage_equivalent_amplitude,
    damage_equivalent_cycles,
    pseudo_damage,
    rainflow_damage,
)
from onboard.durability.design import DesignFactor, design_factor, simulation_accuracy
from onboard.durability.events import (
    Event,
    EventCategory,
    EventTable,
    find_events,
    service_r_e_threshold,
)
from onboard.durability.matrix import (
    RainflowMatrix,
    class_edges,
    from_to_matrix,
    range_mean_matrix,
)
from onboard.durability.part import (
    EXAMPLE_PART,
    Life,
    Part,
    check_unit,
    column_unit,
    extrapolate_life,
    load_part,
    ride_distance_m,
    ride_duration_s,
)
from onboard.durability.rainflow import (
    RESIDUE_METHODS,
    FourPointCounter,
    RainflowResult,
    ResidueMethod,
    rainflow,
    residue_cycles,
)
from onboard.durability.ratio import DamageRatioWindows, damage_ratio_windows, distance_steps_m
from onboard.durability.sn_curve import (
    MINER_RULES,
    MinerDamage,
    MinerRule,
    SNCurve,
    fkm_amplitude,
    miner_damage,
)
from onboard.durability.spectrum import LoadSpectrum, load_spectrum, load_spectrum_of_matrix
from onboard.durability.turning_points import turning_points

__all__ = [
    "EXAMPLE_PART",
    "KERNEL",
    "MINER_RULES",
    "RESIDUE_METHODS",
    "Collected",
    "CrossingCounter",
    "CycleCollector",
    "Cycles",
    "DamageCounter",
    "DamageRatioWindows",
    "DamageResult",
    "DamageWindow",
    "DesignFactor",
    "Event",
    "EventCategory",
    "EventTable",
    "FourPointCounter",
    "LevelCrossings",
    "Life",
    "LoadSpectrum",
    "MatrixEdges",
    "MinerDamage",
    "MinerRule",
    "NanPolicy",
    "Part",
    "RainflowMatrix",
    "RainflowResult",
    "ResidueMethod",
    "SNCurve",
    "TurningPoints",
    "check_unit",
    "class_edges",
    "collect",
    "column_unit",
    "crossing_levels",
    "cumulative_damage",
    "cumulative_damage_of",
    "cycle_damage",
    "damage",
    "damage_equivalent_amplitude",
    "damage_equivalent_cycles",
    "damage_ratio_windows",
    "damage_window",
    "design_factor",
    "distance_steps_m",
    "extrapolate_life",
    "find_events",
    "fkm_amplitude",
    "from_to_matrix",
    "level_crossings",
    "load_part",
    "load_spectrum",
    "load_spectrum_of_matrix",
    "miner_damage",
    "pseudo_damage",
    "rainflow",
    "rainflow_damage",
    "range_mean_matrix",
    "residue_cycles",
    "ride_distance_m",
    "ride_duration_s",
    "service_r_e_threshold",
    "signal_edges",
    "simulation_accuracy",
    "turning_points",
]
