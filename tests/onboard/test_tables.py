"""``onboard classify --format parquet``: the per-second records as a Parquet table."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

from motoprofile.cli import main
from onboard.classified_log import read_classified_log

pq = pytest.importorskip("pyarrow.parquet", reason="--format parquet needs pyarrow")


@pytest.fixture(scope="module")
def ride(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("ride")
    assert main(["onboard", "simulate", "--out", str(d / "ride.blf"), "--leg", "150:C:10:40",
                 "--start-time", "2026-05-01T08:30:00Z"]) == 0
    return d / "ride.blf"


def test_the_table_holds_every_second_of_the_log(ride: Path, tmp_path: Path, capsys) -> None:
    out = tmp_path / "ride.json"
    assert main(["onboard", "classify", str(ride), "-o", str(out), "--format", "parquet",
                 "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["table"] == str(tmp_path / "ride.parquet")
    log = read_classified_log(out)
    table = pq.read_table(tmp_path / "ride.parquet")
    assert table.num_rows == len(log.seconds) > 20
    rows = table.to_pylist()
    for r, rec in zip(rows, log.seconds, strict=True):
        assert r["t_s"] == rec.t_s and r["class"] == rec.road_class
        assert r["reason"] == rec.reason and r["distance_m"] == rec.distance_m
        assert r["speed_mps"] == rec.speed_mps  # None where the log has null
        assert (r["time_utc"] - log.start_time).total_seconds() == pytest.approx(rec.t_s,
                                                                               abs=1e-6)
    meta = {k.decode(): v.decode() for k, v in table.schema.metadata.items()}
    assert meta["log_id"] == log.log_id and meta["vehicle_id"] == log.vehicle_id
    assert meta["schema"] == "motoprofile.seconds/1"
    assert {"C"} <= {r["class"] for r in rows}
    pd = pytest.importorskip("pandas")
    frame = pd.read_parquet(tmp_path / "ride.parquet")
    assert len(frame) == len(log.seconds) and str(frame["time_utc"].dt.tz) == "UTC"


def test_a_batch_writes_a_table_per_log(ride: Path, tmp_path: Path, capsys) -> None:
    assert main(["onboard", "classify", str(ride), "-o", str(tmp_path / "out") + "/",
                 "--executor", "serial", "--format", "parquet", "--quiet"]) == 0
    capsys.readouterr()
    table = pq.read_table(tmp_path / "out" / "ride.blf.classified.parquet")
    log = read_classified_log(tmp_path / "out" / "ride.blf.classified.json")
    assert table.num_rows == len(log.seconds)


def test_without_pyarrow_the_message_says_which_extra(ride: Path, tmp_path: Path, capsys,
                                                      monkeypatch) -> None:
    monkeypatch.setitem(sys.modules, "pyarrow", None)
    assert main(["onboard", "classify", str(ride), "-o", str(tmp_path / "r.json"),
                 "--format", "parquet"]) == 2
    err = capsys.readouterr().err
    assert "pip install 'motoprofile[parquet]'" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "r.json").exists()  # refused before any work
