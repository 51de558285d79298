"""The ``motoprofile fleet`` commands on a throwaway SQLite database."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest

import motoprofile.cli
from fleet.db.engine import Database
from fleet.db.migrate import head_revision, upgrade
from fleet.services.auth import authenticate, list_tokens
from fleet.services.ingest import ingest_log
from fleet.settings import Settings
from fleet.testing import make_log
from motoprofile.cli import main
from onboard.damage_matrix import (
    DamageMatrix,
    read_damage_matrix,
    to_json_dict,
    write_damage_matrix,
)

from ..api.test_logs import body
from ..conftest import make_client


@pytest.fixture(autouse=True)
def only_fleet(monkeypatch) -> None:
    # only the group under test, so that another package's half-built CLI cannot break this
    monkeypatch.setattr(motoprofile.cli, "_GROUPS", ("fleet.cli",))


@pytest.fixture
def url(tmp_path: Path) -> str:
    return f"sqlite:///{tmp_path}/cli.sqlite3"


def test_token_create_prints_the_token_alone(url, capsys) -> None:
    assert main(["fleet", "token", "create", "--scope", "vehicle", "--vehicle", "bike-1",
                 "--database", url]) == 0
    out = capsys.readouterr().out
    token = out.strip()
    assert out == token + "\n" and token.startswith("mpf_") and len(token) > 40
    db = Database(Settings(database_url=url))
    p = authenticate(db, token)
    assert p.scope == "vehicle" and p.vehicle_id == "bike-1"
    assert main(["fleet", "token", "list", "--database", url]) == 0
    listing = capsys.readouterr().out
    assert "bike-1" in listing and token not in listing  # secrets are never shown again
    assert main(["fleet", "token", "revoke", "1", "--database", url]) == 0
    assert main(["fleet", "token", "revoke", "1", "--database", url]) == 2
    assert "no active token" in capsys.readouterr().err
    assert main(["fleet", "token", "create", "--scope", "vehicle", "--database", url]) == 2
    db.dispose()


def test_matrices_rank_customers(url, tmp_path: Path, capsys) -> None:
    m = DamageMatrix.from_array("fz_front_n", "vertical", np.ones((8, 12)), source="cli test")
    write_damage_matrix(tmp_path / "m.json", m)
    assert main(["fleet", "matrices", "import", str(tmp_path / "m.json"), "--database", url]) == 0
    assert "stored as version 1" in capsys.readouterr().out
    assert main(["fleet", "matrices", "export", "fz_front_n", "-o", str(tmp_path / "o.json"),
                 "--database", url]) == 0
    assert read_damage_matrix(tmp_path / "o.json") == m
    db = Database(Settings(database_url=url))
    admin = authenticate(db, _token(url, capsys, "admin"))
    for i, v in enumerate(["bike-a", "bike-b"]):
        ingest_log(db, body(make_log(v, i, 50 + 100 * i)), admin)
    db.dispose()
    capsys.readouterr()
    assert main(["fleet", "rank", "--load", "fz_front_n", "--percentile", "50",
                 "--database", url]) == 0
    table = capsys.readouterr().out
    assert table.index("bike-b") < table.index("bike-a") and "design-relevant at P50" in table
    assert main(["fleet", "rank", "--load", "fz_front_n", "--json", "--database", url]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["customers"][0]["vehicle_id"] == "bike-b" and doc["customer_count"] == 2
    assert main(["fleet", "customers", "list", "--database", url]) == 0
    assert "bike-a" in capsys.readouterr().out
    assert main(["fleet", "customers", "profile", "bike-a", "-o", str(tmp_path / "p.json"),
                 "--database", url]) == 0
    assert json.loads((tmp_path / "p.json").read_text())["vehicle_id"] == "bike-a"
    assert main(["fleet", "rank", "--load", "nope", "--database", url]) == 2
    assert "no damage matrix" in capsys.readouterr().err


def _token(url: str, capsys, scope: str) -> str:
    capsys.readouterr()
    main(["fleet", "token", "create", "--scope", scope, "--database", url])
    return capsys.readouterr().out.strip()


def test_default_database_is_sqlite_in_the_data_dir(tmp_path: Path, monkeypatch, capsys) -> None:
    monkeypatch.delenv("MOTOPROFILE_DATABASE_URL", raising=False)
    monkeypatch.setenv("MOTOPROFILE_DATA_DIR", str(tmp_path / "data"))
    assert main(["fleet", "migrate"]) == 0
    assert (tmp_path / "data" / "fleet.sqlite3").exists()
    assert f"schema at {head_revision()}" in capsys.readouterr().out


def test_bad_database_url(capsys) -> None:
    assert main(["fleet", "migrate", "--database", "mysql://x/y"]) == 2
    assert "not supported" in capsys.readouterr().err


def test_import_of_replay_output_ranks_with_the_median(url, tmp_path: Path, capsys) -> None:
    """issue 14 item 2: 'fleet matrices import OUT/*.json' of 'replay damage-matrix -o OUT'
    stored <load>.json, .min.json, .max.json as versions 1-3 of one load and ranked with
    the newest, the min."""
    out = tmp_path / "OUT"
    out.mkdir()
    base = np.arange(96, dtype=float).reshape(8, 12) + 1.0
    files = {"median": "fz_front_n.json", "min": "fz_front_n.min.json",
             "max": "fz_front_n.max.json"}
    factor = {"median": 1.0, "min": 0.5, "max": 4.0}
    for stat, name in files.items():
        write_damage_matrix(out / name, DamageMatrix.from_array(
            "fz_front_n", "vertical", base * factor[stat], statistic=stat, source="replay"))
    paths = sorted(str(p) for p in out.glob("*.json"))  # what the shell makes of OUT/*.json
    assert main(["fleet", "matrices", "import", *paths, "--database", url]) == 0
    said = capsys.readouterr().out
    for stat, name in files.items():
        assert f"{name}: fz_front_n {stat} (vertical) stored as version 1" in said
    db = Database(Settings(database_url=url))
    admin = authenticate(db, _token(url, capsys, "admin"))
    log = make_log("bike-a", 0, 300)
    ingest_log(db, body(log), admin)
    db.dispose()
    counts = np.asarray(log.histograms.vertical.counts_s, dtype=float)
    for argv, stat in (([], "median"), (["--statistic", "max"], "max"),
                       (["--statistic", "min"], "min")):
        capsys.readouterr()
        assert main(["fleet", "rank", "--load", "fz_front_n", "--json", *argv,
                     "--database", url]) == 0
        doc = json.loads(capsys.readouterr().out)
        assert doc["statistic"] == stat and doc["matrix_version"] == 1
        # Eq. 4.2 with the matrix of that statistic
        assert doc["design_relevant"]["damage_score"] == pytest.approx(
            float((counts * base * factor[stat]).sum()), rel=1e-12)
    assert main(["fleet", "rank", "--load", "fz_front_n", "--database", url]) == 0
    assert "fz_front_n (vertical, matrix v1, median)" in capsys.readouterr().out
    # a second import of the same files changes nothing
    assert main(["fleet", "matrices", "import", *paths, "--database", url]) == 0
    assert capsys.readouterr().out.count("unchanged, version 1") == 3
    assert main(["fleet", "matrices", "export", "fz_front_n", "--statistic", "max", "-o",
                 str(tmp_path / "max.json"), "--database", url]) == 0
    assert read_damage_matrix(tmp_path / "max.json") == read_damage_matrix(out / files["max"])


def test_matrices_list_json_is_the_api_document(url, tmp_path: Path, capsys) -> None:
    for stat in ("median", "max"):
        write_damage_matrix(tmp_path / f"{stat}.json", DamageMatrix.from_array(
            "fz_front_n", "vertical", np.ones((8, 12)), statistic=stat, source="t"))
        assert main(["fleet", "matrices", "import", str(tmp_path / f"{stat}.json"),
                     "--database", url]) == 0
    capsys.readouterr()
    assert main(["fleet", "matrices", "list", "--json", "--database", url]) == 0
    doc = json.loads(capsys.readouterr().out)  # one JSON document on stdout, nothing else
    assert [(m["load"], m["statistic"], m["kind"], m["version"]) for m in doc["matrices"]] == [
        ("fz_front_n", "median", "vertical", 1), ("fz_front_n", "max", "vertical", 1)]
    assert doc["matrices"][1]["matrix"] == to_json_dict(read_damage_matrix(tmp_path / "max.json"))
    assert doc["matrices"][0]["created_at"].startswith("20")
    assert main(["fleet", "matrices", "list", "--statistic", "max", "--json",
                 "--database", url]) == 0
    assert [m["statistic"] for m in json.loads(capsys.readouterr().out)["matrices"]] == ["max"]
    assert main(["fleet", "matrices", "list", "--database", url]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 2 and lines[0].split()[:4] == ["fz_front_n", "median", "vertical", "v1"]


def test_token_create_output_writes_a_private_file_and_never_overwrites(url, tmp_path: Path,
                                                                         capsys) -> None:
    old = os.umask(0o022)  # the usual umask, under which '> admin.token' gives 0644
    try:
        out = tmp_path / "admin.token"
        assert main(["fleet", "token", "create", "--scope", "admin", "--output", str(out),
                     "--database", url]) == 0
        printed = capsys.readouterr()
        assert printed.out == ""  # the secret is in the file only
        assert f"to {out}, readable by you only" in printed.err
        assert out.stat().st_mode & 0o777 == 0o600
        token = out.read_text()
        assert token.endswith("\n") and token.count("\n") == 1
        db = Database(Settings(database_url=url))
        assert authenticate(db, token.strip()).scope == "admin"
        # an existing file is refused before any token is made
        assert main(["fleet", "token", "create", "--scope", "analyst", "--output", str(out),
                     "--database", url]) == 2
        assert "exists" in capsys.readouterr().err and out.read_text() == token
        assert len(list_tokens(db)) == 1
        # --force replaces it, privately
        out.chmod(0o644)
        assert main(["fleet", "token", "create", "--scope", "analyst", "--output", str(out),
                     "--force", "--database", url]) == 0
        assert out.stat().st_mode & 0o777 == 0o600 and out.read_text() != token
        assert authenticate(db, out.read_text().strip()).scope == "analyst"
        assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".token-")] == []
        # a bad scope/vehicle combination makes no token and leaves no empty file
        bad = tmp_path / "bike.token"
        assert main(["fleet", "token", "create", "--scope", "vehicle", "--output", str(bad),
                     "--database", url]) == 2
        assert not bad.exists() and len(list_tokens(db)) == 2
        db.dispose()
    finally:
        os.umask(old)


def test_customers_and_tokens_list_as_json_like_the_api(url, capsys) -> None:
    # the same documents as GET /v1/customers and GET /v1/tokens, so scripts can use either
    db = Database(Settings(database_url=url))
    upgrade(db)
    admin = authenticate(db, _token(url, capsys, "admin"))
    for i, v in enumerate(["bike-b", "bike-a", "bike-c"]):
        ingest_log(db, body(make_log(v, i, 40 + 10 * i)), admin)
    main(["fleet", "token", "create", "--scope", "vehicle", "--vehicle", "bike-a",
          "--label", "tank bag", "--database", url])
    main(["fleet", "token", "revoke", "2", "--database", url])
    capsys.readouterr()
    assert main(["fleet", "customers", "list", "--limit", "2", "--json", "--database", url]) == 0
    page = json.loads(capsys.readouterr().out)
    assert [c["vehicle_id"] for c in page["customers"]] == ["bike-a", "bike-b"]
    assert page["next_after"] == "bike-b"
    assert main(["fleet", "customers", "list", "--after", "bike-b", "--json",
                 "--database", url]) == 0
    rest = json.loads(capsys.readouterr().out)
    assert [c["vehicle_id"] for c in rest["customers"]] == ["bike-c"]
    assert rest["next_after"] is None
    assert main(["fleet", "token", "list", "--json", "--database", url]) == 0
    tokens = json.loads(capsys.readouterr().out)
    assert [(t["id"], t["scope"], t["vehicle_id"], t["label"]) for t in tokens] == [
        (1, "admin", None, ""), (2, "vehicle", "bike-a", "tank bag")]
    assert tokens[0]["revoked_at"] is None and tokens[1]["revoked_at"] is not None
    with make_client(db) as c:
        token = _token(url, capsys, "admin")
        h = {"Authorization": f"Bearer {token}"}
        assert c.get("/v1/customers", params={"limit": 2}, headers=h).json() == page
        api_tokens = c.get("/v1/tokens", headers=h).json()
    assert api_tokens[:2] == tokens
    assert main(["fleet", "customers", "list", "--limit", "0", "--database", url]) == 2
    db.dispose()


def test_logs_and_customers_delete_from_the_command_line(url, tmp_path: Path, capsys) -> None:
    db = Database(Settings(database_url=url))
    upgrade(db)
    admin = authenticate(db, _token(url, capsys, "admin"))
    logs = [make_log("bike-a", i, 60 + 20 * i) for i in range(3)]
    for g in [*logs, make_log("bike-b", 0, 50), make_log("bike-b", 1, 50)]:
        ingest_log(db, body(g), admin)
    db.dispose()
    capsys.readouterr()
    assert main(["fleet", "logs", "list", "bike-a", "--json", "--database", url]) == 0
    listed = json.loads(capsys.readouterr().out)
    assert [g["log_id"] for g in listed["logs"]] == [g.log_id for g in logs]
    assert listed["logs"][0]["start_time"] == "2026-05-01T08:00:00Z"
    assert main(["fleet", "logs", "delete", logs[1].log_id, "no-such-log", "--json",
                 "--database", url]) == 1  # one was not stored: exit 1, the other deleted
    out = json.loads(capsys.readouterr().out)
    assert out == {"deleted": [{"log_id": logs[1].log_id, "vehicle_id": "bike-a",
                                "logs_left": 2}], "not_found": ["no-such-log"]}
    assert main(["fleet", "logs", "delete", logs[0].log_id, "--database", url]) == 0
    assert f"deleted {logs[0].log_id} of bike-a (1 logs left)" in capsys.readouterr().out
    assert main(["fleet", "customers", "delete", "bike-b", "--json", "--database", url]) == 0
    erased = json.loads(capsys.readouterr().out)
    assert erased["deleted"][0]["vehicle_id"] == "bike-b"
    assert erased["deleted"][0]["deleted_logs"] == 2 and erased["not_found"] == []
    assert main(["fleet", "customers", "delete", "bike-b", "--database", url]) == 1
    assert "no customer bike-b" in capsys.readouterr().out
    assert main(["fleet", "customers", "list", "--json", "--database", url]) == 0
    remaining = json.loads(capsys.readouterr().out)["customers"]
    assert [(c["vehicle_id"], c["logs"]) for c in remaining] == [("bike-a", 1)]
    assert main(["fleet", "logs", "list", "bike-b", "--database", url]) == 2
    assert "no customer" in capsys.readouterr().err
