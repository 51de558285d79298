"""Damage matrices: the document, its validation, and the Eq. 4.2 / 5.6 product."""

from __future__ import annotations

import copy
import json
import re
from pathlib import Path

import numpy as np
import pytest

from onboard.damage_matrix import (
    DamageMatrix,
    damage_scores,
    from_json_dict,
    read_damage_matrix,
    to_json_dict,
    validate_damage_matrix,
    write_damage_matrix,
)
from onboard.errors import InputError, SchemaError
from onboard.histograms import lateral_valid_cells

_ = None
# thesis Table 4.6 (F_Z,ft, median, normalised to B at 10 m/s), rows A..H (the
# printed table has H on top); "-" cells (special/misuse, Fig. 4.10) are None.
TABLE_4_6 = [
    [0.00, 0.04, 0.23, 0.25, 0.33, 0.96, 1.18, 2.44, 3.35, 3.96, 10, 10],
    [0.02, 1.00, 6.84, 6.82, 13, 38, 71, 99, 114, 157, 302, 175],
    [0.38, 35, 151, 210, 422, 628, 896, 914, 1146, 709, 1358, 1234],
    [6.63, 598, 2096, 2407, 4056, 4271, 4509, 7289, 7649, 7563, _, _],
    [268, 4367, 10840, _, _, _, _, _, _, _, _, _],
    [833, 10981, _, _, _, _, _, _, _, _, _, _],
    [12292, 14415, _, _, _, _, _, _, _, _, _, _],
    [_, _, _, _, _, _, _, _, _, _, _, _],
]


def test_the_shipped_table_4_6_is_the_thesis_table() -> None:
    from onboard.damage_matrix import TABLE_4_6_FZ_FRONT

    assert [list(r) for r in TABLE_4_6_FZ_FRONT] == TABLE_4_6


# thesis Table 4.8, n_ij(k) of the measured ride, rows A..H
TABLE_4_8 = [
    [1, 4, 14, 10, 25, 22, 19, 1, 0, 0, 0, 0],
    [0, 0, 5, 17, 31, 34, 27, 2, 0, 0, 0, 0],
    [0, 0, 0, 4, 18, 8, 9, 2, 0, 0, 0, 0],
    [0, 0, 0, 0, 2, 0, 0, 0, 0, 0, 0, 0],
    *([0] * 12 for _k in range(4)),
]


def table_4_6() -> DamageMatrix:
    return DamageMatrix.from_array("fz_front_n", "vertical", TABLE_4_6, source="thesis Table 4.6")


def test_table_4_8_on_table_4_6_by_hand() -> None:
    # Eq. 4.2 by hand, row by row:
    # A: 4*0.04 + 14*0.23 + 10*0.25 + 25*0.33 + 22*0.96 + 19*1.18 + 1*2.44 = 60.11
    # B: 5*6.84 + 17*6.82 + 31*13 + 34*38 + 27*71 + 2*99                 = 3960.14
    # C: 4*210 + 18*422 + 8*628 + 9*896 + 2*914                          = 23352
    # D: 2*4056                                                          = 8112
    s = damage_scores(np.array(TABLE_4_8), table_4_6())
    assert s.damage_score[0] == pytest.approx(60.11 + 3960.14 + 23352 + 8112, rel=1e-12)
    assert s.uncovered_s[0] == 0  # thesis: "all occurring entries are part of service loads"
    assert s.counted_s[0] == sum(map(sum, TABLE_4_8)) == 255


def test_null_cells_are_uncovered_not_zero() -> None:
    n = np.zeros((8, 12), dtype=np.int64)
    n[7, 0] = 3   # H at 5 m/s: null in Table 4.6
    n[4, 3] = 2   # E at 20 m/s: null
    n[0, 1] = 10  # A at 10 m/s: 0.04
    s = damage_scores(n, table_4_6())
    assert s.damage_score[0] == pytest.approx(0.4, rel=1e-12)
    assert s.uncovered_s[0] == 5 and s.counted_s[0] == 10


def test_many_customers_vectorised_equals_one_by_one() -> None:
    rng = np.random.default_rng(3)
    n = rng.integers(0, 50, size=(7, 8, 12))
    m = table_4_6()
    many = damage_scores(n, m)
    for k in range(7):
        one = damage_scores(n[k], m)
        assert many.damage_score[k] == pytest.approx(one.damage_score[0], rel=1e-12)
        assert many.uncovered_s[k] == one.uncovered_s[0]
    with pytest.raises(InputError, match="shape"):
        damage_scores(np.zeros((12, 12)), m)


def lateral_values() -> list[list[float | None]]:
    valid = lateral_valid_cells()
    return [[float(i + j) if valid[i, j] else None for j in range(12)] for i in range(12)]


def test_lateral_eq_5_6_sums_only_the_triangle() -> None:
    m = DamageMatrix.from_array("fy_front_n", "lateral", lateral_values())
    valid = lateral_valid_cells()
    # Eq. 5.6: J(i) = I - (i - 1) cells in row i (thesis numbering from the
    # smallest curvature); 12 + 11 + ... + 1 = 78 service cells
    assert int(m.service_mask().sum()) == 78 == int(valid.sum())
    n = np.ones((12, 12), dtype=np.int64)
    s = damage_scores(n, m)
    expected = sum(i + j for i in range(12) for j in range(12) if valid[i, j])
    assert s.damage_score[0] == expected
    assert s.uncovered_s[0] == 144 - 78


def test_round_trip_and_file(tmp_path: Path) -> None:
    m = table_4_6()
    doc = to_json_dict(m)
    assert doc["schema"] == "motoprofile.damage-matrix/1"
    assert doc["rows"] == list("ABCDEFGH") and doc["speed_bins_mps"][0] == 5
    assert doc["values"][7][0] is None
    assert from_json_dict(json.loads(json.dumps(doc))) == m
    write_damage_matrix(tmp_path / "m.json", m)
    assert read_damage_matrix(tmp_path / "m.json") == m
    lat = DamageMatrix.from_array("fy", "lateral", lateral_values(), statistic="max")
    write_damage_matrix(tmp_path / "l.json", lat)
    assert read_damage_matrix(tmp_path / "l.json") == lat


@pytest.mark.parametrize(("change", "message"), [
    (lambda d: d.update(schema="motoprofile.damage-matrix/2"), "upgrade motoprofile"),
    (lambda d: d.update(schema="something"), "not a motoprofile damage matrix"),
    (lambda d: d.update(kind="diagonal"), "kind"),
    (lambda d: d.update(load="fz front"), "load"),
    (lambda d: d.update(statistic="mean"), "statistic"),
    (lambda d: d.update(rows=list("HGFEDCBA")), "rows"),
    (lambda d: d.update(speed_bins_mps=list(range(10, 130, 10))), "speed_bins_mps"),
    (lambda d: d["values"].pop(), "values"),
    (lambda d: d["values"][0].pop(), r"values\[0\]"),
    (lambda d: d["values"][1].__setitem__(2, -1.0), r"values\[1\]\[2\]"),
    (lambda d: d["values"][1].__setitem__(2, "7"), r"values\[1\]\[2\]"),
    (lambda d: d["values"][1].__setitem__(2, True), r"values\[1\]\[2\]"),
    (lambda d: d.update(values=[[None] * 12 for _ in range(8)]), "every cell is null"),
    (lambda d: d.update(extra=1), "unknown key"),
    (lambda d: d.pop("source"), "source: missing"),
])
def test_invalid_documents(change, message) -> None:
    doc = copy.deepcopy(to_json_dict(table_4_6()))
    change(doc)
    problems = validate_damage_matrix(doc)
    assert any(re.search(message, p) for p in problems), problems
    with pytest.raises(SchemaError, match=message):
        from_json_dict(doc)


def test_lateral_cell_above_one_g_must_be_null() -> None:
    values = lateral_values()
    values[0][11] = 1.0  # 0.3924 1/m at 60 m/s is 144 g
    with pytest.raises(InputError, match=r"values\[0\]\[11\].*must be null"):
        DamageMatrix.from_array("fy", "lateral", values)


def test_file_errors(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="no such file"):
        read_damage_matrix(tmp_path / "missing.json")
    (tmp_path / "nan.json").write_text('{"values": [NaN]}')
    with pytest.raises(SchemaError, match="null"):
        read_damage_matrix(tmp_path / "nan.json")
    (tmp_path / "t.json").write_text('{"schema": "motoprofile.damage-matrix/1"')
    with pytest.raises(SchemaError, match="not a JSON document"):
        read_damage_matrix(tmp_path / "t.json")
