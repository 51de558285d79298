"""End-to-end tests of ``motoprofile replay track`` and of the fleet client.

The fleet service here is a small FastAPI app in this file that serves a
customer profile and a ranking the way the API of docs/architecture.md §5.2 does (the real fleet
service is tested against this client separately).
"""

from __future__ import annotations

import json
import socket
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import uvicorn
from fastapi import FastAPI, Header, HTTPException
from fastapi.testclient import TestClient
from testsupport.synthetic_profiles import synthetic_profile

from motoprofile.cli import main
from onboard.customer_profile import to_json_dict, write_customer_profile
from replay.crg import read_crg
from replay.errors import FleetRequestError
from replay.fleet_client import (
    design_relevant_customer,
    fetch_profile,
    parse_load_at,
    read_token,
)

_TOKEN = "analyst-secret"
_PROFILE = synthetic_profile(3.0, seed=5, log_km=1.5, vehicle_id="bike-42")


def _app() -> FastAPI:
    app = FastAPI()

    def auth(authorization: str | None) -> None:
        if authorization != f"Bearer {_TOKEN}":
            raise HTTPException(401, "no token")

    @app.get("/v1/customers/{vehicle_id}/profile")
    def profile(vehicle_id: str, authorization: str | None = Header(None)) -> dict[str, Any]:
        auth(authorization)
        if vehicle_id != "bike-42":
            raise HTTPException(404, "unknown customer")
        return to_json_dict(_PROFILE)

    @app.get("/v1/ranking")
    def ranking(load: str, percentile: float,
                authorization: str | None = Header(None)) -> dict[str, Any]:
        auth(authorization)
        return {"load": load, "percentile": percentile,
                "customers": [{"vehicle_id": "bike-42", "damage_score": 2.0, "rank": 1,
                               "uncovered_seconds": 0}],
                "design_relevant": {"vehicle_id": "bike-42", "damage_score": 2.0}}

    return app


def test_fleet_client_with_a_test_client() -> None:
    client = TestClient(_app())
    prof = fetch_profile("", "bike-42", _TOKEN, client=client)
    assert prof.vehicle_id == "bike-42" and len(prof.seconds) == len(_PROFILE.seconds)
    assert design_relevant_customer("", "fz_front_n", 95.0, _TOKEN, client=client) == "bike-42"
    with pytest.raises(FleetRequestError, match="refused"):
        fetch_profile("", "bike-42", "wrong", client=TestClient(_app()))
    with pytest.raises(FleetRequestError, match="404"):
        fetch_profile("", "bike-7", _TOKEN, client=client)
    with pytest.raises(FleetRequestError, match="cannot reach"):
        fetch_profile("http://127.0.0.1:9", "bike-42", _TOKEN)
    assert parse_load_at("fz_front_n@95") == ("fz_front_n", 95.0)
    with pytest.raises(FleetRequestError, match="LOAD@PERCENTILE"):
        parse_load_at("fz_front_n")


def test_token_from_file_or_environment(tmp_path: Path) -> None:
    f = tmp_path / "token"
    f.write_text("abc\n", encoding="utf-8")
    assert read_token(f) == "abc"
    assert read_token(None, {"MOTOPROFILE_TOKEN": "xyz"}) == "xyz"
    assert read_token(None, {}) is None
    with pytest.raises(FleetRequestError, match="cannot read"):
        read_token(tmp_path / "missing")


@pytest.fixture(scope="module")
def fleet_url() -> Iterator[str]:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    server = uvicorn.Server(uvicorn.Config(_app(), host="127.0.0.1", port=port,
                                           log_level="warning"))
    thread = threading.Thread(target=server.run, daemon=True)
    thread.start()
    deadline = time.monotonic() + 20
    while not server.started and time.monotonic() < deadline:
        time.sleep(0.05)
    yield f"http://127.0.0.1:{port}"
    server.should_exit = True
    thread.join(timeout=10)


@pytest.fixture(scope="module")
def profile_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    p = tmp_path_factory.mktemp("profile") / "customer.json"
    write_customer_profile(p, _PROFILE)
    return p


def _files(out: Path) -> set[str]:
    return {str(p.relative_to(out)) for p in out.rglob("*") if p.is_file()}


def test_track_from_a_profile_file(tmp_path: Path, profile_file: Path,
                                   capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "out"
    rc = main(["replay", "track", "--profile", str(profile_file), "--seeds", "2",
               "--rider", "beginner", "--rider", "expert", "-o", str(out), "--jobs", "1",
               "--json"])
    assert rc == 0
    summary = json.loads(capsys.readouterr().out)  # --json: one document on stdout
    assert summary == json.loads((out / "summary.json").read_text())
    assert summary["schema"] == "motoprofile.replay-summary/1"
    expected = {"summary.json", "trajectory.png", "speed-beginner.png", "speed-expert.png"}
    for k in (0, 1):
        expected |= {f"seed-{k}/{n}" for n in ("road.crg", "road.xodr", "road.png",
                                                 "speed-beginner.csv", "speed-expert.csv")}
    assert _files(out) == expected
    assert not list(tmp_path.glob(".out.*"))  # no partial directory left
    # Table 4.11: per rider and seed; the speed profile does not depend on the seed.
    runs = summary["runs"]
    assert len(runs) == 4
    durations = {(r["rider"], r["seed"]): r["duration_s"] for r in runs}
    assert durations[("beginner", 0)] == durations[("beginner", 1)]
    assert durations[("beginner", 0)] > durations[("expert", 0)]
    assert all(r["max_friction_use"] <= 1 + 1e-9 for r in runs)
    # Seeds give different roads of the same statistics.
    z0 = read_crg(out / "seed-0" / "road.crg").z_m[:, 1]
    z1 = read_crg(out / "seed-1" / "road.crg").z_m[:, 1]
    assert not np.allclose(z0, z1)
    assert summary["spread"]["rms_m"]["min"] > 0
    header = (out / "seed-1" / "speed-expert.csv").read_text().splitlines()[0]
    assert header == "t_s,s_m,speed_mps,accel_lon_mps2,accel_lat_mps2,curvature_1pm,class"


def test_existing_output_is_refused_or_replaced(tmp_path: Path, profile_file: Path,
                                                capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "out"
    out.mkdir()
    (out / "keep.txt").write_text("mine")
    args = ["replay", "track", "--profile", str(profile_file), "--seeds", "1", "--rider",
            "advanced", "-o", str(out), "--no-plots", "--jobs", "1"]
    assert main(args) == 2
    assert "not empty" in capsys.readouterr().err and _files(out) == {"keep.txt"}
    assert main([*args, "--force"]) == 0
    assert "keep.txt" not in _files(out) and "seed-0/road.crg" in _files(out)


@pytest.mark.parametrize(("extra", "message"), [
    (["--rider", "racer"], "unknown rider"),
    (["--band", "2.83:0.011"], "0 < n_min < n_max"),
    (["--fleet", "http://127.0.0.1:9"], "not both"),
    (["--seeds", "0"], "at least 1"),
])
def test_bad_input_gives_one_line_and_writes_nothing(
        tmp_path: Path, profile_file: Path, capsys: pytest.CaptureFixture[str],
        extra: list[str], message: str) -> None:
    out = tmp_path / "out"
    rc = main(["replay", "track", "--profile", str(profile_file), "-o", str(out),
               "--no-plots", *extra])
    err = capsys.readouterr().err
    assert rc == 2 and message in err and err.count("\n") == 1
    assert not out.exists() and not list(tmp_path.iterdir())


def test_bad_profile_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    doc = to_json_dict(_PROFILE)
    doc["seconds"][3]["class"] = "Z"
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(doc))
    rc = main(["replay", "track", "--profile", str(bad), "-o", str(tmp_path / "o"),
               "--no-plots"])
    assert rc == 2 and "unknown road class" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_failure_midway_leaves_nothing(tmp_path: Path, profile_file: Path,
                                       monkeypatch: pytest.MonkeyPatch) -> None:
    import replay.run

    def boom(*args: Any, **kwargs: Any) -> None:
        raise OSError("disk full")

    monkeypatch.setattr(replay.run, "write_crg", boom)
    with pytest.raises(OSError, match="disk full"):
        main(["replay", "track", "--profile", str(profile_file), "-o", str(tmp_path / "o"),
              "--no-plots", "--jobs", "1", "--seeds", "1"])
    assert list(tmp_path.iterdir()) == []


def test_track_from_the_fleet_service(tmp_path: Path, fleet_url: str,
                                      monkeypatch: pytest.MonkeyPatch,
                                      capsys: pytest.CaptureFixture[str]) -> None:
    token = tmp_path / "token"
    token.write_text(_TOKEN)
    out = tmp_path / "by-id"
    assert main(["replay", "track", "--fleet", fleet_url, "--customer", "bike-42",
                 "--token-file", str(token), "--seeds", "1", "--rider", "expert", "-o",
                 str(out), "--no-plots", "--jobs", "1"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["source"] == {"kind": "fleet", "url": fleet_url, "vehicle_id": "bike-42"}
    monkeypatch.setenv("MOTOPROFILE_TOKEN", _TOKEN)
    out2 = tmp_path / "relevant"
    assert main(["replay", "track", "--fleet", fleet_url, "--design-relevant",
                 "fz_front_n@95", "--seeds", "1", "--rider", "expert", "-o", str(out2),
                 "--no-plots", "--jobs", "1"]) == 0
    s2 = json.loads((out2 / "summary.json").read_text())
    assert s2["source"]["load"] == "fz_front_n" and s2["source"]["percentile"] == 95.0
    assert s2["track"]["length_m"] == summary["track"]["length_m"]
    monkeypatch.setenv("MOTOPROFILE_TOKEN", "wrong")
    capsys.readouterr()
    assert main(["replay", "track", "--fleet", fleet_url, "--customer", "bike-42", "-o",
                 str(tmp_path / "x"), "--no-plots"]) == 2
    assert "refused" in capsys.readouterr().err


def test_progress_bar_draws_on_request() -> None:
    import io

    from replay.progress import ProgressBar

    stream = io.StringIO()
    bar = ProgressBar(stream, enabled=True, width=10)
    bar(0.5, "half")
    bar(1.0, "done")
    text = stream.getvalue()
    assert "[#####.....]  50 %  half" in text and text.endswith("\n")
    quiet = io.StringIO()
    ProgressBar(quiet)(0.5, "x")  # not a terminal: nothing
    assert quiet.getvalue() == ""


def test_an_analyst_token_goes_over_plain_http_only_to_this_machine(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # The uploader's rule (onboard.uploader.check_fleet_url) holds for replay's
    # fleet client too: refused before any connection is tried.
    token = tmp_path / "analyst.token"
    token.write_text("mp_analyst_token\n")
    out = tmp_path / "out"
    rc = main(["replay", "track", "--fleet", "http://192.0.2.7:9", "--customer", "bike-1",
               "--token-file", str(token), "-o", str(out)])
    err = capsys.readouterr().err
    assert rc == 2 and "plain http to another machine" in err and "--insecure-http" in err
    assert err.count("\n") == 1 and not out.exists()
    # Told so, the client is made (no request is sent here: tests stay on loopback).
    from replay.fleet_client import _client

    with _client("http://192.0.2.7:9", "tok", None, insecure_http=True) as c:
        assert c.headers["Authorization"] == "Bearer tok"
    with _client("http://127.0.0.1:9", "tok", None) as c:  # this machine: no flag needed
        assert str(c.base_url).startswith("http://127.0.0.1:9")
