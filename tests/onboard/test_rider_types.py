"""Thesis Table 4.5 in one place: onboard.rider_types, read by replay's riders and the
fleet's population personas alike (issue 19, item 8)."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from fleet.errors import FleetConfigError
from fleet.population.personas import load_personas
from onboard.rider_types import TABLE_4_5, TABLE_4_5_CLASSES
from replay.riders import BUILTIN_RIDERS

# thesis Table 4.5: g_th in g and v(r) in m/s for the classes A..E
THESIS_TABLE_4_5 = {"beginner": (0.36, (36, 28, 17, 8, 5)),
                    "advanced": (0.68, (48, 39, 23, 14, 8)),
                    "expert": (1.00, (60, 50, 30, 20, 10))}

PERSONA = """
[persona.a]
share = 1.0
distance = { median_km = 5000, sigma = 0 }
classes = { share = { A = 1.0 } }
speed = { A = { mean_mps = 20, sd_mps = 0 } }
"""


def test_the_table_is_thesis_table_4_5() -> None:
    assert TABLE_4_5_CLASSES == ("A", "B", "C", "D", "E")
    assert {n: (r.lateral_g, r.max_speed_mps) for n, r in TABLE_4_5.items()} == THESIS_TABLE_4_5


def test_replay_and_fleet_read_the_same_values() -> None:
    # The shipped population personas name their riders; the fleet resolves the names
    # through the same table replay builds its built-in riders from.
    rider_of = {"commuter": "beginner", "tourer": "advanced", "sporty": "expert",
                "offroad": "advanced"}
    personas = {p.name: p for p in load_personas().personas}
    assert set(personas) == set(rider_of)
    for persona, name in rider_of.items():
        p, r = personas[persona], BUILTIN_RIDERS[name]
        assert p.lateral_g == r.lateral_g == TABLE_4_5[name].lateral_g
        assert p.max_speed_mps[:5] == r.speed_mps[:5] == TABLE_4_5[name].max_speed_mps
        # F..H: the table gives nothing; the fleet does not cap, replay takes E's speed
        assert p.max_speed_mps[5:] == (math.inf,) * 3
        assert r.speed_mps[5:] == (TABLE_4_5[name].max_speed_mps[-1],) * 3


def test_a_persona_names_a_rider_or_gives_a_table(tmp_path: Path) -> None:
    named, table = tmp_path / "named.toml", tmp_path / "table.toml"
    named.write_text(PERSONA + 'rider = "Expert"\n')
    table.write_text(PERSONA + "rider = { lateral_g = 1.0, max_speed_mps = "
                     "{ A = 60, B = 50, C = 30, D = 20, E = 10 } }\n")
    by_name, by_table = load_personas(named).personas[0], load_personas(table).personas[0]
    assert (by_name.lateral_g, by_name.max_speed_mps) == (by_table.lateral_g,
                                                          by_table.max_speed_mps)
    assert by_name.max_speed_mps == (60.0, 50.0, 30.0, 20.0, 10.0) + (math.inf,) * 3


def test_an_unknown_rider_name_is_refused_with_the_choices(tmp_path: Path) -> None:
    f = tmp_path / "p.toml"
    f.write_text(PERSONA + 'rider = "racer"\n')
    with pytest.raises(FleetConfigError, match=r"persona\.a\.rider: unknown rider 'racer'.*"
                       r"beginner, advanced, expert"):
        load_personas(f)
