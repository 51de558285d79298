"""GET /v1/ranking: Eq. 4.2 / 5.6 against hand-computed values, percentiles, uncovered time."""

from __future__ import annotations

import threading
from datetime import timedelta

import numpy as np
import pytest

from fleet import cells
from fleet.errors import InvalidDocument
from fleet.services.ranking import nearest_rank, score_cells
from fleet.testing import T0
from onboard.classified_log import (
    ClassifiedLog,
    SecondRecord,
    VehicleModelRef,
    histograms_from_records,
    make_log_id,
    to_json_dict,
    vehicle_fingerprint,
)
from onboard.damage_matrix import DamageMatrix, damage_scores
from onboard.damage_matrix import to_json_dict as matrix_json
from onboard.histograms import LATERAL_ROWS_1PM, ROAD_CLASSES, SPEED_BINS_MPS

from ...onboard.test_damage_matrix import TABLE_4_6, TABLE_4_8, lateral_values
from .test_logs import post


def log_from_counts(vehicle_id: str, counts: list[list[int]], index: int = 0,
                    lateral: dict[tuple[int, int], int] | None = None,
                    speed_scale: float = 1.0) -> ClassifiedLog:
    """A log whose vertical histogram is exactly ``counts`` (rows A..H x speed bins):
    one second per count at the bin's centre speed; ``lateral`` adds seconds in curves."""
    recs = []
    for i, row in enumerate(counts):
        for j, n in enumerate(row):
            for _ in range(n):
                v = SPEED_BINS_MPS[j]
                recs.append((v, ROAD_CLASSES[i], None))
    for (i, j), n in (lateral or {}).items():
        recs += [(SPEED_BINS_MPS[j], None, LATERAL_ROWS_1PM[i])] * n
    seconds = tuple(SecondRecord(float(k), v * speed_scale, v, klass,
                                 None if klass else "curve_only", c)
                    for k, (v, klass, c) in enumerate(recs))
    start = T0 + timedelta(hours=index)
    return ClassifiedLog(
        log_id=make_log_id(vehicle_id, start, "counts"), vehicle_id=vehicle_id,
        start_time=start, duration_s=float(len(seconds)),
        distance_m=sum(r.distance_m for r in seconds),
        vehicle_model=VehicleModelRef("t", vehicle_fingerprint({})), classifier={},
        seconds=seconds, curves=(), histograms=histograms_from_records(seconds))


def put(client, tokens, matrix: DamageMatrix) -> None:
    r = client.put(f"/v1/damage-matrices/{matrix.load}", json=matrix_json(matrix),
                   headers=tokens.admin)
    assert r.status_code in (200, 201), r.text


def table_4_6() -> DamageMatrix:
    return DamageMatrix.from_array("fz_front_n", "vertical", TABLE_4_6, source="Table 4.6")


def test_table_4_8_customer_on_table_4_6(client, tokens) -> None:
    put(client, tokens, table_4_6())
    assert post(client, log_from_counts("thesis", TABLE_4_8), tokens.admin).status_code == 201
    r = client.get("/v1/ranking?load=fz_front_n&percentile=50", headers=tokens.analyst)
    assert r.status_code == 200
    doc = r.json()
    # hand-computed in tests/onboard/test_damage_matrix.py: 60.11 + 3960.14 + 23352 + 8112
    assert doc["customers"][0]["damage_score"] == pytest.approx(35484.25, rel=1e-12)
    assert doc["customers"][0]["uncovered_seconds"] == 0
    assert doc["design_relevant"] == {"vehicle_id": "thesis", "rank": 1,
                                      "damage_score": doc["customers"][0]["damage_score"]}


def test_uncovered_exposure_and_several_loads(client, tokens) -> None:
    put(client, tokens, table_4_6())
    ones = DamageMatrix.from_array("ones", "vertical", np.ones((8, 12)))
    put(client, tokens, ones)
    counts = [[0] * 12 for _ in range(8)]
    counts[0][1] = 10   # A, 10 m/s: 0.04 each
    counts[7][0] = 4    # H, 5 m/s: null in Table 4.6
    counts[4][5] = 3    # E, 30 m/s: null
    assert post(client, log_from_counts("rough", counts), tokens.admin).status_code == 201
    doc = client.get("/v1/ranking?load=fz_front_n&load=ones", headers=tokens.analyst).json()
    first, second = doc["rankings"]
    assert first["load"] == doc["load"] == "fz_front_n"
    assert first["customers"][0]["damage_score"] == pytest.approx(0.4, rel=1e-12)
    assert first["customers"][0]["uncovered_seconds"] == 7 == first["uncovered_seconds"]
    assert second["load"] == "ones" and second["customers"][0]["damage_score"] == 17.0
    assert second["customers"][0]["uncovered_seconds"] == 0


def test_lateral_matrix_eq_5_6(client, tokens) -> None:
    lat = DamageMatrix.from_array("fy_front_n", "lateral", lateral_values())
    put(client, tokens, lat)
    lateral = {(11, 11): 2, (0, 0): 5, (0, 5): 3}  # (0, 5): 0.39 1/m at 30 m/s is > 1 g
    log = log_from_counts("curvy", [[0] * 12 for _ in range(8)], lateral=lateral)
    assert post(client, log, tokens.admin).status_code == 201
    c = client.get("/v1/ranking?load=fy_front_n", headers=tokens.analyst).json()["customers"][0]
    # values[i][j] = i + j: 2 * (11 + 11) + 5 * 0 = 44; 3 s above 1 g are uncovered
    assert c["damage_score"] == 44.0 and c["uncovered_seconds"] == 3


def test_rank_order_percentile_ties_and_per_1000_km(client, tokens) -> None:
    put(client, tokens, DamageMatrix.from_array("ones", "vertical", np.ones((8, 12))))
    # 20 customers c00..c19 with 1..20 seconds at A/5 m/s; c05 and c06 tie
    for k in range(20):
        n = [[0] * 12 for _ in range(8)]
        n[0][0] = k + 1 if k != 6 else 6
        log = log_from_counts(f"c{k:02d}", n, speed_scale=1.0 + k)
        assert post(client, log, tokens.admin).status_code == 201
    doc = client.get("/v1/ranking?load=ones&percentile=95", headers=tokens.analyst).json()
    order = [c["vehicle_id"] for c in doc["customers"]]
    assert order[:2] == ["c19", "c18"] and order.index("c05") + 1 == order.index("c06")
    assert [c["rank"] for c in doc["customers"]] == list(range(1, 21))
    # nearest rank: ceil(0.95 * 20) = 19th ascending = rank 2
    assert doc["design_relevant"]["vehicle_id"] == "c18" and doc["design_relevant"]["rank"] == 2
    assert client.get("/v1/ranking?load=ones&percentile=100", headers=tokens.analyst).json()[
        "design_relevant"]["vehicle_id"] == "c19"
    med = client.get("/v1/ranking?load=ones&percentile=50&limit=3", headers=tokens.analyst
                     ).json()
    assert len(med["customers"]) == 3 and med["customer_count"] == 20
    assert med["design_relevant"]["rank"] == 11  # 10th ascending of 20
    km = client.get("/v1/ranking?load=ones&per_1000_km=true", headers=tokens.analyst).json()
    c0 = next(c for c in km["customers"] if c["vehicle_id"] == "c00")
    # c00: 1 s at 5 m/s, distance_m = 5 m per second -> 1 / (5 m / 1e6 m)
    assert c0["damage_score"] == pytest.approx(1 / (5 / 1e6), rel=1e-12)
    assert km["per_1000_km"] is True


def test_ranking_errors(client, tokens) -> None:
    h = tokens.analyst
    assert client.get("/v1/ranking?load=none", headers=h).status_code == 404
    assert client.get("/v1/ranking", headers=h).status_code == 422
    put(client, tokens, table_4_6())
    assert client.get("/v1/ranking?load=fz_front_n&percentile=0", headers=h).status_code == 422
    assert client.get("/v1/ranking?load=fz_front_n&percentile=101", headers=h
                      ).status_code == 422
    empty = client.get("/v1/ranking?load=fz_front_n", headers=h).json()
    assert empty["customers"] == [] and empty["design_relevant"] is None


@pytest.mark.parametrize(("p", "n", "want"), [(95, 20, 19), (100, 20, 20), (50, 20, 10),
                                              (50, 21, 11), (1, 20, 1), (0.001, 3, 1),
                                              (95, 1, 1), (30, 10, 3)])
def test_nearest_rank(p, n, want) -> None:
    assert nearest_rank(p, n) == want


def test_nearest_rank_range() -> None:
    with pytest.raises(InvalidDocument):
        nearest_rank(0, 10)


def test_sparse_scores_equal_the_dense_product() -> None:
    rng = np.random.default_rng(4)
    dense = np.where(rng.random((50, cells.N_CELLS)) < 0.2,
                     rng.integers(1, 1000, (50, cells.N_CELLS)), 0)
    dense[7] = 0  # a customer without cells
    blobs = [cells.encode(n, n * 1.0) for n in dense]
    lon = rng.random((11, 12))
    lon[0, 0] = np.nan  # a null cell
    ms = (table_4_6(), DamageMatrix.from_array("fy", "lateral", lateral_values()),
          DamageMatrix.from_array("fx", "longitudinal", lon))
    score, unc = score_cells(blobs, ms)
    cut = {"vertical": slice(0, 96), "lateral": slice(96, 240),
           "longitudinal": slice(240, 372)}
    for j, m in enumerate(ms):
        want = damage_scores(dense[:, cut[m.kind]].reshape(50, -1, 12), m)
        np.testing.assert_allclose(score[:, j], want.damage_score, rtol=1e-12)
        # cell 372, the riding seconds of logs without a longitudinal histogram, is
        # uncovered in a longitudinal ranking and in no other
        extra = dense[:, 372] if m.kind == "longitudinal" else 0
        assert np.array_equal(unc[:, j], want.uncovered_s + extra)


def test_log_from_counts_gives_the_counts() -> None:
    log = log_from_counts("x", TABLE_4_8)
    assert [list(r) for r in log.histograms.vertical.counts_s] == TABLE_4_8
    assert to_json_dict(log)["histograms"]["vertical"]["counts"] == TABLE_4_8


def test_cached_scores_follow_new_logs_and_matrix_versions(client, tokens, database) -> None:
    from fleet.services.ranking import rank_customers

    put(client, tokens, table_4_6())
    n = [[0] * 12 for _ in range(8)]
    n[1][1] = 10  # B at 10 m/s: 1.00 each
    assert post(client, log_from_counts("a", n), tokens.admin).status_code == 201
    first = client.get("/v1/ranking?load=fz_front_n", headers=tokens.analyst).json()
    assert [(c["vehicle_id"], c["damage_score"]) for c in first["customers"]] == [("a", 10.0)]
    n[1][1] = 30
    assert post(client, log_from_counts("a", n, index=1), tokens.admin).status_code == 201
    assert post(client, log_from_counts("b", n), tokens.admin).status_code == 201
    second = client.get("/v1/ranking?load=fz_front_n", headers=tokens.analyst).json()
    assert [(c["vehicle_id"], c["damage_score"]) for c in second["customers"]] == [
        ("a", 40.0), ("b", 30.0)]
    twos = DamageMatrix.from_array("fz_front_n", "vertical", np.full((8, 12), 2.0))
    put(client, tokens, twos)
    third = client.get("/v1/ranking?load=fz_front_n", headers=tokens.analyst).json()
    assert third["matrix_version"] == 2
    assert [(c["vehicle_id"], c["damage_score"]) for c in third["customers"]] == [
        ("a", 80.0), ("b", 60.0)]
    # a cold cache (another worker, say) gives the same answer
    database.derived.clear()
    cold = rank_customers(database, ["fz_front_n"], 95.0)[0]
    assert [(c.vehicle_id, c.damage_score) for c in cold.customers] == [("a", 80.0),
                                                                         ("b", 60.0)]


def test_warm_cache_scores_everyone_before_the_first_ranking(tokens, database) -> None:
    from fleet.services.ranking import ScoreCache, warm_cache

    from ..conftest import make_client

    n = [[0] * 12 for _ in range(8)]
    n[1][1] = 10
    with make_client(database, warm_ranking=True) as c:
        assert post(c, log_from_counts("a", n), tokens.admin).status_code == 201
        assert post(c, log_from_counts("b", n, index=1), tokens.admin).status_code == 201
        assert ScoreCache.of(database).watermark is None  # nothing read yet
        # a new matrix version warms the cache of the database it was stored in
        put(c, tokens, table_4_6())
        for thread in threading.enumerate():
            if thread.name == "warm-ranking":
                thread.join(timeout=60)
        cache = ScoreCache.of(database)
        assert sorted(cache.vehicle_id) == ["a", "b"]
        assert cache.watermark is not None
        assert set(cache.scores) == {("fz_front_n", "median", 1)}
        np.testing.assert_array_equal(cache.scores[("fz_front_n", "median", 1)][0], [10.0, 10.0])
        m = c.get("/v1/metrics").text
        assert "motoprofile_ranking_cache_customers 2" in m
        assert "motoprofile_ranking_warmup_seconds NaN" not in m
    # a second load keeps the first one's scores; a newer version replaces them
    lat = DamageMatrix.from_array("fy_front_n", "lateral", lateral_values())
    from fleet.services.matrices import put_matrix

    put_matrix(database, "fy_front_n", matrix_json(lat))
    assert warm_cache(database) == 2
    assert set(ScoreCache.of(database).scores) == {("fz_front_n", "median", 1),
                                                   ("fy_front_n", "median", 1)}
    put_matrix(database, "fz_front_n", matrix_json(
        DamageMatrix.from_array("fz_front_n", "vertical", np.full((8, 12), 2.0))))
    assert warm_cache(database) == 2
    assert set(ScoreCache.of(database).scores) == {("fz_front_n", "median", 2),
                                                   ("fy_front_n", "median", 1)}
    np.testing.assert_array_equal(ScoreCache.of(database).scores[("fz_front_n", "median", 2)][0],
                                  [20.0, 20.0])


def test_ranking_uses_the_median_unless_asked_and_says_which(client, tokens) -> None:
    # thesis Table 4.6 is a table of medians; min and max series beside it (scaled copies)
    for stat, factor in (("median", 1.0), ("max", 3.0), ("min", 0.25)):
        values = [[None if x is None else x * factor for x in row] for row in TABLE_4_6]
        put(client, tokens, DamageMatrix.from_array("fz_front_n", "vertical", values,
                                                    statistic=stat, source="Table 4.6"))
    assert post(client, log_from_counts("thesis", TABLE_4_8), tokens.admin).status_code == 201
    doc = client.get("/v1/ranking?load=fz_front_n", headers=tokens.analyst).json()
    assert doc["statistic"] == doc["rankings"][0]["statistic"] == "median"
    assert doc["matrix_version"] == 1
    # Eq. 4.2 by hand in tests/onboard/test_damage_matrix.py: 35484.25 with Table 4.6
    assert doc["customers"][0]["damage_score"] == pytest.approx(35484.25, rel=1e-12)
    for stat, factor in (("max", 3.0), ("min", 0.25), ("median", 1.0)):
        r = client.get(f"/v1/ranking?load=fz_front_n&statistic={stat}", headers=tokens.analyst)
        assert r.json()["statistic"] == stat
        assert r.json()["design_relevant"]["damage_score"] == pytest.approx(35484.25 * factor,
                                                                             rel=1e-12)
    assert client.get("/v1/ranking?load=fz_front_n&statistic=mean", headers=tokens.analyst
                      ).status_code == 422
