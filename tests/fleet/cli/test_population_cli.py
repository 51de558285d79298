"""``motoprofile fleet population`` on matrix files and on a throwaway SQLite database.

Real-fleet reference values are computed by hand from Eq. 4.2 with thesis
Table 4.6 (tests/onboard/test_damage_matrix.py) on logs whose histograms are
exactly the given counts (tests/fleet/api/test_ranking.py ``log_from_counts``).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

import motoprofile.cli
from fleet.db.engine import Database
from fleet.population.personas import load_personas
from fleet.population.sampling import draw_population
from fleet.population.scores import score_population
from fleet.services.auth import authenticate, create_token
from fleet.services.ingest import ingest_log
from fleet.settings import Settings
from motoprofile.cli import main
from onboard.damage_matrix import DamageMatrix, write_damage_matrix

from ...onboard.test_damage_matrix import TABLE_4_6, lateral_values
from ..api.test_logs import body
from ..api.test_ranking import log_from_counts

N = 3000


@pytest.fixture(autouse=True)
def only_fleet(monkeypatch) -> None:
    # only the group under test, so that another package's half-built CLI cannot break this
    monkeypatch.setattr(motoprofile.cli, "_GROUPS", ("fleet.cli",))


def table_4_6(load: str = "fz_front_n", factor: float = 1.0,
              statistic: str = "median") -> DamageMatrix:
    values = [[None if x is None else x * factor for x in row] for row in TABLE_4_6]
    return DamageMatrix.from_array(load, "vertical", values, statistic=statistic,
                                   source="thesis Table 4.6")


@pytest.fixture
def matrices(tmp_path: Path) -> Path:
    d = tmp_path / "matrices"
    d.mkdir()
    write_damage_matrix(d / "fz_front_n.json", table_4_6())
    # as replay damage-matrix writes it: skipped unless --statistic min
    write_damage_matrix(d / "fz_front_n.min.json", table_4_6(factor=0.5, statistic="min"))
    write_damage_matrix(d / "fz_rear_n.json", table_4_6("fz_rear_n", 0.8))
    write_damage_matrix(d / "fy_front_n.json",
                        DamageMatrix.from_array("fy_front_n", "lateral", lateral_values()))
    return d


def run_json(capsys, *argv: str) -> dict:
    capsys.readouterr()
    assert main(["fleet", "population", *argv, "--json"]) == 0
    out = capsys.readouterr().out
    return json.loads(out)


def test_json_report_from_matrix_files_is_reproducible(matrices: Path, capsys) -> None:
    args = ("--matrices", str(matrices), "--customers", str(N), "--seed", "4",
            "--percentile", "50", "--percentile", "99", "--bootstrap", "500")
    doc = run_json(capsys, *args)
    assert doc["schema"] == "motoprofile.population-report/1" and doc["customers"] == N
    assert [p["name"] for p in doc["personas"]["personas"]] == ["commuter", "tourer", "sporty",
                                                                 "offroad"]
    assert sum(p["customers"] for p in doc["personas"]["personas"]) == N
    assert [x["load"] for x in doc["loads"]] == ["fy_front_n", "fz_front_n", "fz_rear_n"]
    assert doc["bootstrap"]["replicates"] == 500
    # the same scores an independent run of the library gives (nearest rank)
    pop = draw_population(load_personas(), N, 4)
    s = score_population(pop, [table_4_6()]).damage_score[:, 0]
    fz = doc["loads"][1]
    for p, pct in zip(fz["percentiles"], (50, 99), strict=True):
        assert p["damage_score"] == np.sort(s)[int(np.ceil(pct / 100 * N)) - 1]
        assert p["ci_low"] <= p["damage_score"] <= p["ci_high"]
        assert p["persona"] in ("commuter", "tourer", "sporty", "offroad")
    assert sum(fz["top"]["persona_shares"].values()) == pytest.approx(1.0)
    assert fz["top"]["customers"] == 150
    # a linear matrix scales every score: fz_rear_n = 0.8 x fz_front_n
    assert doc["loads"][2]["mean"] == pytest.approx(0.8 * fz["mean"], rel=1e-12)
    assert run_json(capsys, *args) == doc
    other = run_json(capsys, *(("5" if a == "4" else a) for a in args))
    assert other["seed"] == 5 and other["loads"] != doc["loads"]


def test_table_and_options(matrices: Path, capsys) -> None:
    assert main(["fleet", "population", "--matrices", str(matrices / "fz_front_n.json"),
                 "--customers", "500", "--per-1000-km", "--top-percent", "10"]) == 0
    out = capsys.readouterr().out
    assert "damage score per 1000 km" in out and "P95" in out and "top 10 % (50 customers)" in out
    assert "fz_front_n (vertical, median," in out and "fz_rear_n" not in out
    doc = run_json(capsys, "--matrices", str(matrices), "--customers", "500",
                   "--load", "fz_rear_n", "--bootstrap", "0")
    assert [x["load"] for x in doc["loads"]] == ["fz_rear_n"]
    assert doc["loads"][0]["percentiles"][0]["ci_low"] is None


def test_statistic_chooses_the_matrices_of_a_folder(matrices: Path, capsys) -> None:
    args = ("--customers", "500", "--seed", "3", "--load", "fz_front_n", "--bootstrap", "0")
    median = run_json(capsys, "--matrices", str(matrices), *args)["loads"][0]
    low = run_json(capsys, "--matrices", str(matrices), *args, "--statistic", "min")["loads"][0]
    assert (median["statistic"], low["statistic"]) == ("median", "min")
    assert low["matrix"].endswith("fz_front_n.min.json")
    # the min file is Table 4.6 x 0.5: every score halves exactly (the same customers)
    assert [p["damage_score"] for p in low["percentiles"]] == [
        0.5 * p["damage_score"] for p in median["percentiles"]]
    # the files named one by one (a shell glob) give the same as the folder
    named = sorted(str(f) for f in matrices.glob("*.json"))
    assert run_json(capsys, "--matrices", *named, *args, "--statistic", "min")["loads"][0] == low
    capsys.readouterr()
    assert main(["fleet", "population", "--matrices", str(matrices / "fz_front_n.min.json"),
                 *args]) == 2
    assert "no median damage matrix" in capsys.readouterr().err


def test_user_errors_exit_2_with_a_clear_message(matrices: Path, tmp_path: Path,
                                                 capsys, monkeypatch) -> None:
    def err(*argv: str) -> str:
        capsys.readouterr()
        assert main(["fleet", "population", "--matrices", str(matrices), *argv]) == 2
        return capsys.readouterr().err

    bad = tmp_path / "bad.toml"
    bad.write_text((Path(__file__).parents[3] / "fleet/data/personas.toml").read_text()
                   .replace("pace_sigma = 0.08", "pace_sgima = 0.08", 1))
    assert f"{bad}: persona.commuter.speed.pace_sgima: unknown key" in err("--personas", str(bad))
    assert "no damage matrix for load(s) nope" in err("--load", "nope")
    assert "--customers must be" in err("--customers", "0")
    assert "--percentile must be in (0, 100]" in err("--percentile", "0")
    assert "--confidence" in err("--confidence", "1.5")
    write_damage_matrix(tmp_path / "huge.json", table_4_6("fz_rear_n", factor=1e300))
    said = err(str(tmp_path / "huge.json"))  # Table 4.6 x 1e300: the service's bound
    assert "huge.json: values[0][1]: " in said and "is above 1e+100" in said
    write_damage_matrix(tmp_path / "again.json", table_4_6(factor=2.0))
    assert "two median matrices for load 'fz_front_n'" in err(str(tmp_path / "again.json"))
    empty = tmp_path / "empty"
    empty.mkdir()
    capsys.readouterr()
    assert main(["fleet", "population", "--matrices", str(empty)]) == 2
    assert "no <load>.json damage matrices" in capsys.readouterr().err
    monkeypatch.setitem(sys.modules, "matplotlib", None)  # as if not installed
    assert "--plot needs matplotlib" in err("--plot", str(tmp_path / "p.png"))


def test_help_teaches(capsys) -> None:
    with pytest.raises(SystemExit):
        main(["fleet", "population", "--help"])
    out = capsys.readouterr().out
    assert "Section 5.5" in out and "examples:" in out and "--compare-fleet" in out


def _seed_fleet(url: str) -> None:
    db = Database(Settings(database_url=url))
    admin = authenticate(db, create_token(db, "admin").token)
    a = [[0] * 12 for _ in range(8)]
    a[0][3] = 100  # 100 s on class A at 20 m/s: 2 km, d = 0.25 per s
    b = [[0] * 12 for _ in range(8)]
    b[2][1] = 50  # 50 s on class C at 10 m/s: 0.5 km, d = 35 per s
    for i, (vid, counts) in enumerate((("bike-a", a), ("bike-b", b))):
        ingest_log(db, body(log_from_counts(vid, counts, i)), admin)
    db.dispose()


def test_compare_fleet_ranks_real_customers_per_1000_km(tmp_path: Path, matrices: Path,
                                                       capsys) -> None:
    url = f"sqlite:///{tmp_path}/fleet.sqlite3"
    capsys.readouterr()
    assert main(["fleet", "matrices", "import", str(matrices / "fz_front_n.json"),
                 "--database", url]) == 0
    empty = run_json(capsys, "--compare-fleet", "--database", url, "--customers", "100")
    assert empty["loads"][0]["fleet"]["customers"] == 0
    assert empty["loads"][0]["fleet"]["design_relevant"] == []
    _seed_fleet(url)
    doc = run_json(capsys, "--compare-fleet", "--database", url, "--customers", str(N),
                   "--percentile", "50", "--percentile", "95")
    (load,) = doc["loads"]  # the stored matrices: only fz_front_n
    fleet = load["fleet"]
    assert fleet["customers"] == 2 and fleet["without_distance"] == 0
    # by hand: bike-a 100 s x 0.25 / 0.002 thousand km = 12,500; bike-b 50 x 35 / 0.0005
    # = 3,500,000. Nearest rank: P50 -> ordinal 1 (bike-a, rank 2); P95 -> ordinal 2.
    p50, p95 = fleet["design_relevant"]
    assert (p50["vehicle_id"], p50["rank"]) == ("bike-a", 2)
    assert (p95["vehicle_id"], p95["rank"]) == ("bike-b", 1)
    assert p50["damage_score"] == pytest.approx(12_500.0, rel=1e-9)
    assert p95["damage_score"] == pytest.approx(3_500_000.0, rel=1e-9)
    pop = score_population(draw_population(load_personas(), N, 0), [table_4_6()])
    per_km = pop.per_1000_km()[:, 0]
    for p in (p50, p95):
        assert p["population_percentile"] == pytest.approx(
            100 * np.count_nonzero(per_km <= p["damage_score"]) / N, abs=1e-9)
    assert p95["population_damage_score"] == np.sort(per_km)[int(np.ceil(0.95 * N)) - 1]
    # the same comparison with matrix files and the database only for the customers,
    # as a table and with a plot
    png = tmp_path / "pop.png"
    capsys.readouterr()
    assert main(["fleet", "population", "--compare-fleet", "--database", url, "--matrices",
                 str(matrices / "fz_front_n.json"), "--customers", "1000",
                 "--plot", str(png)]) == 0
    out = capsys.readouterr().out
    assert "real fleet per 1000 km: 2 customers" in out and "bike-b (rank 1)" in out
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
