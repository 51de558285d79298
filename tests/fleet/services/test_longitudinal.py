"""The fleet stores, erases and ranks the longitudinal histogram (issue 20).

Logs of this version carry a longitudinal acceleration x speed histogram; logs of an
earlier motoprofile do not, and their riding seconds are kept apart (fleet.cells cell
372) so a longitudinal ranking reports them as uncovered, never as zero damage.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from alembic import command
from sqlalchemy import inspect, text

from fleet import cells
from fleet.db.migrate import alembic_config, current_revision, head_revision, upgrade
from fleet.services.erasure import delete_log
from fleet.services.ingest import ingest_log
from fleet.services.matrices import put_matrix
from fleet.services.ranking import rank_customers
from fleet.testing import make_log
from onboard.classified_log import unmeasured_longitudinal
from onboard.damage_matrix import DamageMatrix, damage_scores
from onboard.damage_matrix import to_json_dict as matrix_json

from ..api.test_logs import body, post
from ..db.test_migrations import empty_database  # noqa: F401 - a fixture
from .test_erasure import ADMIN, aggregate, reference

FX = DamageMatrix.from_array("fx_front_n", "longitudinal",
                             np.linspace(1.0, 2.0, 132).reshape(11, 12), source="test")


def _logs():
    new = [make_log("bike-1", i, 400 + 50 * i, seed=i) for i in (0, 2)]
    old = make_log("bike-1", 1, 500, seed=1, longitudinal=False)
    return new[0], old, new[1]


def test_old_and_new_logs_erase_exactly(client, tokens, database, tmp_path: Path) -> None:
    a, old, b = _logs()
    for log in (a, old, b):
        assert post(client, log, tokens.admin).status_code == 201
    seconds, metres = unmeasured_longitudinal((r.speed_mps for r in old.seconds),
                                              (r.distance_m for r in old.seconds))
    n, d = cells.decode(aggregate(database, "bike-1")["cells"])
    assert n[cells.UNMEASURED_LONGITUDINAL_CELL] == seconds > 0
    assert d[cells.UNMEASURED_LONGITUDINAL_CELL] == metres
    lon = slice(cells.offset_of("longitudinal"), cells.UNMEASURED_LONGITUDINAL_CELL)
    want = a.histograms.longitudinal.counts_array() + b.histograms.longitudinal.counts_array()
    assert np.array_equal(n[lon], want.ravel())
    detail = client.get("/v1/customers/bike-1", headers=tokens.analyst).json()
    assert detail["histograms"]["longitudinal"]["counts"] == want.tolist()
    assert detail["unmeasured_longitudinal_s"] == seconds
    # erase the old log, then a new one: each time bit for bit a database without them
    delete_log(database, old.log_id)
    ref = reference(tmp_path, [a, b])
    assert aggregate(database, "bike-1") == aggregate(ref, "bike-1")
    delete_log(database, a.log_id)
    ref2 = reference(tmp_path, [b])
    assert aggregate(database, "bike-1") == aggregate(ref2, "bike-1")
    ref.dispose()
    ref2.dispose()


def test_a_longitudinal_ranking_scores_the_histogram_and_reports_old_logs(database) -> None:
    a, old, b = _logs()
    c = make_log("bike-2", 0, 300, seed=7)
    for log in (a, old, b, c):
        assert ingest_log(database, body(log), ADMIN).created
    put_matrix(database, "fx_front_n", matrix_json(FX))
    (r,) = rank_customers(database, ["fx_front_n"], 100)
    assert r.kind == "longitudinal" and r.customer_count == 2
    by = {x.vehicle_id: x for x in r.customers}
    for vid, logs in (("bike-1", (a, b)), ("bike-2", (c,))):
        counts = sum(g.histograms.longitudinal.counts_array() for g in logs)
        want = damage_scores(counts[None], FX)
        assert by[vid].damage_score == pytest.approx(float(want.damage_score[0]), rel=1e-12)
    unmeasured, _ = unmeasured_longitudinal((x.speed_mps for x in old.seconds),
                                            (x.distance_m for x in old.seconds))
    assert by["bike-1"].uncovered_seconds == unmeasured and by["bike-2"].uncovered_seconds == 0


def test_0003_puts_old_logs_riding_seconds_where_ingest_does(empty_database,  # noqa: F811
                                                             tmp_path: Path) -> None:
    db = empty_database
    upgrade(db)
    a, old, b = _logs()
    for log in (a, old, b, make_log("bike-2", 0, 200, longitudinal=False)):
        assert ingest_log(db, body(log), ADMIN).created
    after_ingest = {v: aggregate(db, v) for v in ("bike-1", "bike-2")}
    cfg = alembic_config()
    with db.write_engine.begin() as conn:  # the downgrade drops the longitudinal aggregate
        cfg.attributes["connection"] = conn
        command.downgrade(cfg, "0002_matrix_statistic")
    db.dispose()
    columns = {c["name"] for c in inspect(db.engine).get_columns("customers")}
    assert "longitudinal_above_top_speed_s" not in columns
    with db.engine.connect() as conn:
        for (blob,) in conn.execute(text("SELECT cells FROM customers")):
            assert (np.frombuffer(blob, dtype=cells.CELL_DTYPE)["cell"] < 240).all()
    # what a database of the earlier version held; old logs only there, as then: bike-2
    # keeps its aggregate bit for bit, bike-1 loses the cells of its new logs (gone in
    # the downgrade) but the upgrade restores what old logs give
    upgrade(db)
    assert current_revision(db) == head_revision() == "0003_longitudinal_aggregate"
    assert aggregate(db, "bike-2") == after_ingest["bike-2"]
    n, d = cells.decode(aggregate(db, "bike-1")["cells"])
    n0, d0 = cells.decode(after_ingest["bike-1"]["cells"])
    u = cells.UNMEASURED_LONGITUDINAL_CELL
    assert n[u] == n0[u] and d[u] == d0[u] and n[:240].tolist() == n0[:240].tolist()


def test_rank_by_kind_in_the_api_and_the_cli(client, tokens, database, capsys) -> None:
    from motoprofile.cli import main

    for log in _logs():
        assert post(client, log, tokens.admin).status_code == 201
    fx_rear = DamageMatrix.from_array("fx_rear_n", "longitudinal", np.ones((11, 12)),
                                      source="test")
    for m in (FX, fx_rear):
        put_matrix(database, m.load, matrix_json(m))
    r = client.get("/v1/ranking", params={"kind": "longitudinal"}, headers=tokens.analyst)
    assert r.status_code == 200, r.text
    doc = r.json()
    assert [x["load"] for x in doc["rankings"]] == ["fx_front_n", "fx_rear_n"]
    assert {x["kind"] for x in doc["rankings"]} == {"longitudinal"}
    r = client.get("/v1/ranking", params={"kind": "lateral"}, headers=tokens.analyst)
    assert r.status_code == 422 and "no lateral damage matrix" in r.text
    assert client.get("/v1/ranking", headers=tokens.analyst).status_code == 422
    url = str(database.engine.url.render_as_string(hide_password=False))
    capsys.readouterr()
    assert main(["fleet", "rank", "--kind", "longitudinal", "--database", url]) == 0
    out = capsys.readouterr().out
    assert "fx_front_n (longitudinal, matrix v1, median)" in out and "fx_rear_n (" in out
    assert main(["fleet", "rank", "--database", url]) == 2
    assert "name a load (--load fz_front_n) or a kind" in capsys.readouterr().err


def test_a_synthetic_population_leaves_longitudinal_matrices_out() -> None:
    # fleet population's personas have no braking model: scoring them with a longitudinal
    # matrix would give every synthetic customer zero damage, silently
    from fleet.errors import FleetConfigError
    from fleet.population.inputs import select_loads
    from onboard.damage_matrix import TABLE_4_6_FZ_FRONT

    fz = DamageMatrix.from_array("fz_front_n", "vertical", np.array(
        [[np.nan if x is None else x for x in row] for row in TABLE_4_6_FZ_FRONT]),
        source="thesis Table 4.6")
    found = [(fz, "a"), (FX, "b")]
    assert select_loads(found, None) == [(fz, "a")]
    with pytest.raises(FleetConfigError, match="no longitudinal histograms"):
        select_loads(found, ["fz_front_n", "fx_front_n"])
