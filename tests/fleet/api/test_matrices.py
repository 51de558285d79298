"""PUT/GET /v1/damage-matrices: versions, validation, one kind per load, scopes."""

from __future__ import annotations

import copy

import numpy as np

from onboard.damage_matrix import DamageMatrix, to_json_dict
from onboard.histograms import lateral_valid_cells


def vertical(scale: float = 1.0, load: str = "fz_front_n") -> dict:
    values = np.arange(96, dtype=float).reshape(8, 12) * scale
    values[7, :] = np.nan  # class H: special/misuse
    return to_json_dict(DamageMatrix.from_array(load, "vertical", values, source="test"))


def lateral(load: str = "fy_front_n") -> dict:
    values = np.where(lateral_valid_cells(), 1.0, np.nan)
    return to_json_dict(DamageMatrix.from_array(load, "lateral", values, statistic="max"))


def test_versions(client, tokens) -> None:
    h = tokens.admin
    r = client.put("/v1/damage-matrices/fz_front_n", json=vertical(), headers=h)
    assert r.status_code == 201 and r.json()["version"] == 1
    assert r.json()["matrix"] == vertical()
    r = client.put("/v1/damage-matrices/fz_front_n", json=vertical(), headers=h)
    assert r.status_code == 200 and r.json()["version"] == 1
    r = client.put("/v1/damage-matrices/fz_front_n", json=vertical(2.0), headers=h)
    assert r.status_code == 201 and r.json()["version"] == 2
    g = client.get("/v1/damage-matrices/fz_front_n", headers=tokens.analyst).json()
    assert g["version"] == 2 and g["matrix"] == vertical(2.0)
    g1 = client.get("/v1/damage-matrices/fz_front_n?version=1", headers=tokens.analyst)
    assert g1.json()["matrix"] == vertical()
    assert g1.json()["matrix"]["values"][7] == [None] * 12
    assert client.put("/v1/damage-matrices/fy_front_n", json=lateral(), headers=h
                      ).status_code == 201
    listed = client.get("/v1/damage-matrices", headers=tokens.analyst).json()["matrices"]
    assert [(m["load"], m["version"]) for m in listed] == [("fy_front_n", 1), ("fz_front_n", 2)]


def test_errors(client, tokens) -> None:
    h = tokens.admin
    url = "/v1/damage-matrices/fz_front_n"
    assert client.put(url, json=vertical(), headers=tokens.analyst).status_code == 403
    assert client.put(url, json=vertical(), headers=tokens.bike1).status_code == 403
    assert client.put(url, json=vertical(), headers={}).status_code == 401
    r = client.put("/v1/damage-matrices/other", json=vertical(), headers=h)
    assert r.status_code == 422 and "put it to /v1/damage-matrices/fz_front_n" in r.json()[
        "message"]
    bad = copy.deepcopy(vertical())
    bad["values"][2][3] = -5.0
    r = client.put(url, json=bad, headers=h)
    assert r.status_code == 422 and any("values[2][3]" in p for p in r.json()["problems"])
    short = {**vertical(), "values": vertical()["values"][:7]}
    assert client.put(url, json=short, headers=h).status_code == 422
    assert client.put(url, json={**vertical(), "extra": 1}, headers=h).status_code == 422
    assert client.put(url, json={**vertical(), "statistic": "mean"}, headers=h
                      ).status_code == 422
    assert client.put(url, content=b"{not json", headers={**h, "Content-Type":
                                                           "application/json"}
                      ).status_code == 422
    assert client.put(url, json=vertical(), headers=h).status_code == 201
    r = client.put(url, json={**lateral(), "load": "fz_front_n"}, headers=h)
    assert r.status_code == 409 and "vertical" in r.json()["message"]
    assert client.get("/v1/damage-matrices/nope", headers=tokens.analyst).status_code == 404
    assert client.get(f"{url}?version=9", headers=tokens.analyst).status_code == 404
    assert client.get("/v1/damage-matrices/bad%20name", headers=tokens.analyst
                      ).status_code == 422


def three_statistics(load: str = "fz_front_n") -> dict[str, dict]:
    """One load's matrices as 'replay damage-matrix -o OUT' writes them: <load>.json
    (median), <load>.min.json and <load>.max.json, each with its "statistic"."""
    base = np.arange(96, dtype=float).reshape(8, 12)
    base[7, :] = np.nan
    return {s: to_json_dict(DamageMatrix.from_array(load, "vertical", base * f, statistic=s,
                                                     source=f"test {s}"))
            for s, f in (("median", 1.0), ("min", 0.5), ("max", 2.0))}


def test_each_statistic_is_a_series_of_its_own(client, tokens) -> None:
    docs = three_statistics()
    url = "/v1/damage-matrices/fz_front_n"
    # the order a shell glob of OUT/*.json gives: fz_front_n.json, .max.json, .min.json
    for stat in ("median", "max", "min"):
        r = client.put(url, json=docs[stat], headers=tokens.admin)
        assert r.status_code == 201, r.text
        assert (r.json()["statistic"], r.json()["version"]) == (stat, 1)
    # the newest put (min) did not replace the median: a lookup without statistic is median
    g = client.get(url, headers=tokens.analyst).json()
    assert g["statistic"] == g["matrix"]["statistic"] == "median" and g["version"] == 1
    assert g["matrix"] == docs["median"] and g["kind"] == "vertical"
    for stat in ("min", "max"):
        g = client.get(f"{url}?statistic={stat}", headers=tokens.analyst).json()
        assert g["statistic"] == stat and g["matrix"] == docs[stat]
    # versions count per series
    assert client.put(url, json=docs["min"], headers=tokens.admin).status_code == 200
    newer = {**docs["min"], "values": [[None if x is None else x + 1 for x in row]
                                       for row in docs["min"]["values"]]}
    r = client.put(url, json=newer, headers=tokens.admin)
    assert r.status_code == 201 and r.json()["version"] == 2
    assert client.get(url, headers=tokens.analyst).json()["version"] == 1  # median untouched
    assert client.get(f"{url}?statistic=min&version=1", headers=tokens.analyst
                      ).json()["matrix"] == docs["min"]
    r = client.get(f"{url}?statistic=max&version=2", headers=tokens.analyst)
    assert r.status_code == 404 and "version 2 of the max" in r.json()["message"]
    assert client.get(f"{url}?statistic=mean", headers=tokens.analyst).status_code == 422
    listed = client.get("/v1/damage-matrices", headers=tokens.analyst).json()["matrices"]
    assert [(m["load"], m["statistic"], m["version"]) for m in listed] == [
        ("fz_front_n", "median", 1), ("fz_front_n", "min", 2), ("fz_front_n", "max", 1)]
    only = client.get("/v1/damage-matrices?statistic=max", headers=tokens.analyst).json()
    assert [m["statistic"] for m in only["matrices"]] == ["max"]
    # a load keeps one kind across its series
    lat = to_json_dict(DamageMatrix.from_array("fz_front_n", "lateral",
                                               np.where(lateral_valid_cells(), 1.0, np.nan),
                                               statistic="max"))
    assert client.put(url, json=lat, headers=tokens.admin).status_code == 409


def test_a_load_without_the_asked_statistic_says_which_it_has(client, tokens) -> None:
    r = client.put("/v1/damage-matrices/fz_rear_n", json=three_statistics("fz_rear_n")["min"],
                   headers=tokens.admin)
    assert r.status_code == 201
    for path in ("/v1/damage-matrices/fz_rear_n", "/v1/ranking?load=fz_rear_n"):
        r = client.get(path, headers=tokens.analyst)
        assert r.status_code == 404
        assert "it has min matrices" in r.json()["message"], r.json()
    assert client.get("/v1/ranking?load=fz_rear_n&statistic=min", headers=tokens.analyst
                      ).status_code == 200
