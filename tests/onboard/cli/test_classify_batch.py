"""``onboard classify DIR_OR_GLOB... -o OUTDIR``: an archive in batch (issue 18 item 3)."""

from __future__ import annotations

import gzip
import io
import json
import shutil
from pathlib import Path

import pytest

from motoprofile.cli import main
from onboard.batch import (
    STATE_FILE,
    BatchItem,
    BatchOutcome,
    BatchState,
    Progress,
    find_inputs,
    open_executor,
    run_batch,
)
from onboard.errors import ConfigError, InputError

START = "2026-05-01T08:30:00Z"


@pytest.fixture(scope="module")
def rides(tmp_path_factory) -> Path:
    """Two short rides as BLF and decoded CSV (about 25 s each)."""
    d = tmp_path_factory.mktemp("rides")
    assert main(["onboard", "simulate", "--out", str(d / "a.blf"), "--decoded-csv",
                 str(d / "a.csv"), "--leg", "150:C:10:40", "--start-time", START]) == 0
    assert main(["onboard", "simulate", "--out", str(d / "b.asc"), "--leg", "120:B:12",
                 "--start-time", "2026-05-02T09:00:00Z", "--seed", "5"]) == 0
    return d


def _archive(rides: Path, root: Path) -> Path:
    """bike-1/a.blf, bike-1/a.csv, bike-2/b.asc.gz and a broken bike-2/cut.blf."""
    arch = root / "archive"
    (arch / "bike-1").mkdir(parents=True)
    (arch / "bike-2").mkdir()
    shutil.copy(rides / "a.blf", arch / "bike-1" / "a.blf")
    shutil.copy(rides / "a.csv", arch / "bike-1" / "a.csv")
    (arch / "bike-2" / "b.asc.gz").write_bytes(gzip.compress((rides / "b.asc").read_bytes()))
    (arch / "bike-2" / "cut.blf").write_bytes(b"LOGG" + bytes(40))  # a header, nothing else
    (arch / "bike-2" / "notes.txt").write_text("not a log")
    return arch


def _single(src: Path, out: Path, *extra: str) -> bytes:
    assert main(["onboard", "classify", str(src), "-o", str(out), *extra]) == 0
    return out.read_bytes()


def test_a_batch_classifies_every_file_as_alone_and_lists_the_broken(tmp_path: Path, rides,
                                                                     capsys) -> None:
    arch = _archive(rides, tmp_path)
    out = tmp_path / "out"
    rc = main(["onboard", "classify", str(arch), "-o", str(out), "--executor", "local:2",
               "--json"])
    doc = json.loads(capsys.readouterr().out)
    assert rc == 1  # one file failed; the others are done
    assert (doc["files"], doc["classified"], doc["failed"], doc["skipped"]) == (4, 3, 1, 0)
    failed = [o for o in doc["outcomes"] if o["status"] == "failed"]
    assert failed[0]["source"].endswith("cut.blf") and "BLF" in failed[0]["reason"]
    # Outputs mirror the archive, and each is the log of classifying that file alone.
    # (The CSV's time is relative, so both take the file's mtime: the same too.)
    for rel in ("bike-1/a.blf", "bike-1/a.csv", "bike-2/b.asc.gz"):
        batch = (out / f"{rel}.classified.json").read_bytes()
        assert batch == _single(arch / rel, tmp_path / "alone.json"), rel
    state = json.loads((out / STATE_FILE).read_text())
    assert {Path(v["source"]).name: v["status"] for v in state["files"].values()} == {
        "a.blf": "done", "a.csv": "done", "b.asc.gz": "done", "cut.blf": "failed"}


def test_a_second_run_skips_what_is_done_and_retries_what_failed(tmp_path: Path, rides,
                                                                 capsys) -> None:
    arch = _archive(rides, tmp_path)
    out = tmp_path / "out"
    args = ["onboard", "classify", str(arch / "bike-*" / "*"), "-o", str(out),
            "--executor", "serial", "--quiet"]
    assert main(args) == 1
    capsys.readouterr()
    before = (out / "bike-1" / "a.blf.classified.json").stat().st_mtime_ns
    assert main(args) == 1  # the broken file is tried again, and fails again
    text = capsys.readouterr().out
    assert "files already done (skipped)           3" in text
    assert "failed: " in text and "cut.blf" in text
    assert (out / "bike-1" / "a.blf.classified.json").stat().st_mtime_ns == before
    state = BatchState(out)
    assert [o.attempts for o in state.items.values() if o.status == "failed"] == [2]
    # The file repaired (by content: the same key no longer applies), and a file moved
    # to another folder is still known by its content.
    shutil.copy(rides / "a.blf", arch / "bike-2" / "cut.blf")
    (arch / "bike-1" / "a.csv").rename(arch / "bike-2" / "a-moved.csv")
    assert main(args) == 0
    text = capsys.readouterr().out
    assert "files classified                       0" in text  # cut.blf == a.blf by content
    assert "same content as another" in text
    assert "files already done (skipped)           3" in text


def test_the_summary_counts_hours_km_and_rejected_frames(tmp_path: Path, rides,
                                                         capsys) -> None:
    arch = tmp_path / "a"
    arch.mkdir()
    shutil.copy(rides / "a.blf", arch / "a.blf")
    shutil.copy(rides / "b.asc", arch / "b.asc")
    assert main(["onboard", "classify", str(arch / "a.blf"), str(arch / "b.asc"), "-o",
                 str(tmp_path / "o"), "--executor", "serial", "--quiet"]) == 0
    text = capsys.readouterr().out
    logs = [json.loads(p.read_text())
            for p in sorted((tmp_path / "o").glob("*.classified.json"))]
    hours = sum(d["duration_s"] for d in logs) / 3600
    km = sum(d["distance_m"] for d in logs) / 1000
    rows = {line[:30].strip(): line[30:].strip() for line in text.splitlines()}
    assert rows["hours"] == f"{hours:.2f}" and rows["km"] == f"{km:.1f}"
    assert rows["files classified"] == "2" and rows["rides"] == "2"
    assert rows["rejected frames"] == str(sum(sum(d["rejected_frames"].values())
                                              for d in logs))


def test_bad_batch_command_lines_say_what_to_do(tmp_path: Path, rides, capsys) -> None:
    (tmp_path / "f.json").write_text("{}")
    cases = [
        (["onboard", "classify", str(rides / "a.blf"), str(rides / "b.asc")], "needs -o OUTDIR"),
        (["onboard", "classify", str(rides / "a.blf"), str(rides / "b.asc"), "-o",
          str(tmp_path / "f.json")], "is a file"),
        (["onboard", "classify", str(tmp_path / "none-*.blf"), "-o", str(tmp_path / "o")],
         "matches no file"),
        (["onboard", "classify", str(rides / "a.blf"), "--executor", "local:0", "-o",
          str(tmp_path / "o")], "local:N with N >= 1"),
        (["onboard", "classify", str(rides / "a.blf"), "--executor", "ray://x", "-o",
          str(tmp_path / "o")], "use serial, local:N or dask://HOST:PORT"),
        (["onboard", "classify", str(rides / "a.blf"), "--executor", "dask://127.0.0.1:9",
          "-o", str(tmp_path / "o")], "no Dask scheduler answers"),
        (["onboard", "classify", str(rides / "a.blf"), str(rides / "b.asc"), "-o",
          str(tmp_path / "o"), "--plot", "x.png"], "one file at a time"),
        (["onboard", "classify", str(rides / "a.blf"), "--fleet", "http://127.0.0.1:1",
          "-o", str(tmp_path / "o")], "--token-file"),
    ]
    for argv, message in cases:
        assert main(argv) == 2, argv
        err = capsys.readouterr().err
        assert message in err and len(err.strip().splitlines()) == 1, (argv, err)


def test_find_inputs_walks_folders_and_globs(tmp_path: Path) -> None:
    for name in ("x/a.blf", "x/y/b.asc.zst", "x/.hidden.blf", "x/c.txt", "z.trc"):
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / name).write_bytes(b"-")
    files, root = find_inputs([str(tmp_path / "x"), str(tmp_path / "*.trc"),
                               str(tmp_path / "x" / "a.blf")])
    assert [f.relative_to(tmp_path).as_posix() for f in files] == ["x/a.blf", "x/y/b.asc.zst",
                                                                   "z.trc"]
    assert root == tmp_path.resolve()
    (tmp_path / "empty").mkdir()
    (tmp_path / "empty" / "readme.md").write_text("-")
    with pytest.raises(InputError, match="no readable log files"):
        find_inputs([str(tmp_path / "empty")])


def _item(tmp_path: Path, k: int) -> BatchItem:
    return BatchItem(tmp_path / f"{k}.blf", f"key{k}", tmp_path / f"{k}.json", 100)


class _Flaky:
    """Raises (a crashed worker) the first ``crashes`` calls per item, then succeeds."""

    def __init__(self, crashes: int) -> None:
        self.crashes = crashes
        self.calls: dict[str, int] = {}

    def __call__(self, item: BatchItem) -> BatchOutcome:
        self.calls[item.key] = self.calls.get(item.key, 0) + 1
        if self.calls[item.key] <= self.crashes:
            raise RuntimeError("worker killed")
        return BatchOutcome(str(item.path), "done")


def test_a_crashed_worker_is_retried_once_then_listed(tmp_path: Path) -> None:
    items = [_item(tmp_path, k) for k in range(3)]
    once = _Flaky(1)
    got = run_batch(items, once, None, BatchState(tmp_path))
    assert [got[i.key].status for i in items] == ["done"] * 3 and set(once.calls.values()) == {2}
    always = _Flaky(5)
    (tmp_path / "s2").mkdir()
    got = run_batch(items, always, None, BatchState(tmp_path / "s2"))
    assert all(o.status == "failed" and "the worker failed: RuntimeError: worker killed"
               in o.reason for o in got.values())
    assert set(always.calls.values()) == {2}


def test_crash_retries_on_a_process_pool(tmp_path: Path) -> None:
    items = [_item(tmp_path, k) for k in range(4)]
    with open_executor("local:2") as pool:
        got = run_batch(items, _Flaky(0), pool, BatchState(tmp_path))
    assert sorted(got) == sorted(i.key for i in items)


def test_progress_estimates_the_time_left_from_the_bytes_done() -> None:
    now = [0.0]
    stream = io.StringIO()
    p = Progress(4, 400, stream=stream, clock=lambda: now[0])
    assert p.eta_s() is None and "? left" in p.line()
    now[0] = 10.0
    p.advance(100, 0.5, failed=False)  # 100 bytes in 10 s: 300 left take 30 s
    assert p.eta_s() == pytest.approx(30.0)
    now[0] = 20.0
    p.advance(100, 0.5, failed=True)
    assert p.eta_s() == pytest.approx(20.0)
    assert "2/4 files, 1.0 h of data, 1 failed, 20 s left" in stream.getvalue()


def test_a_broken_state_file_is_refused_with_what_to_do(tmp_path: Path) -> None:
    (tmp_path / STATE_FILE).write_text("{not json")
    with pytest.raises(InputError, match="delete it"):
        BatchState(tmp_path)
    (tmp_path / STATE_FILE).write_text('{"schema": "other/9"}')
    with pytest.raises(InputError, match="start afresh"):
        BatchState(tmp_path)


def test_executor_specs() -> None:
    with open_executor("serial") as ex:
        assert ex is None
    for bad in ("local:x", "local:0", "threads"):
        with pytest.raises(ConfigError), open_executor(bad):
            pass


def test_a_batch_uploads_through_the_spool(tmp_path: Path, rides, capsys) -> None:
    from fleet.services.auth import create_token
    from fleet.testing import serve_sqlite
    from onboard.spool import Spool

    arch = tmp_path / "a"
    arch.mkdir()
    shutil.copy(rides / "a.blf", arch / "a.blf")
    shutil.copy(rides / "b.asc", arch / "b.asc")
    with serve_sqlite(tmp_path) as (url, db):
        token_file = tmp_path / "bike.token"
        token_file.write_text(create_token(db, "vehicle", "bike-8").token + "\n")
        assert main(["onboard", "classify", str(arch), "-o", str(tmp_path / "out"),
                     "--vehicle-id", "bike-8", "--fleet", url, "--token-file",
                     str(token_file), "--executor", "serial", "--json"]) == 0
        doc = json.loads(capsys.readouterr().out)
        logs = sorted(json.loads(p.read_text())["log_id"]
                      for p in (tmp_path / "out").glob("*.classified.json"))
        assert sorted(doc["upload"]["uploaded"]) == logs and len(logs) == 2
        assert doc["upload"]["left_in_spool"] == 0 and doc["upload"]["error"] is None
        assert list(Spool(tmp_path / "out" / "spool").pending()) == []


def test_a_batch_on_a_dask_cluster_gives_the_same_logs(tmp_path: Path, rides, capsys) -> None:
    distributed = pytest.importorskip("distributed")
    arch = tmp_path / "a"
    arch.mkdir()
    shutil.copy(rides / "a.blf", arch / "a.blf")
    shutil.copy(rides / "b.asc", arch / "b.asc")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                                  protocol="tcp", host="127.0.0.1",
                                  dashboard_address=None) as cluster:
        address = cluster.scheduler_address.replace("tcp://", "dask://")
        assert main(["onboard", "classify", str(arch), "-o", str(tmp_path / "out"),
                     "--executor", address, "--quiet"]) == 0
    assert "files classified                       2" in capsys.readouterr().out
    assert (tmp_path / "out" / "a.blf.classified.json").read_bytes() == _single(
        arch / "a.blf", tmp_path / "alone.json")


def test_a_second_run_reads_only_new_or_changed_files(tmp_path: Path, rides, capsys,
                                                      monkeypatch) -> None:
    import os

    import onboard.batch

    arch = tmp_path / "a"
    arch.mkdir()
    shutil.copy(rides / "a.blf", arch / "a.blf")
    shutil.copy(rides / "b.asc", arch / "b.asc")
    args = ["onboard", "classify", str(arch), "-o", str(tmp_path / "o"), "--executor",
            "serial", "--quiet"]
    assert main(args) == 0
    hashed: list[str] = []
    real = onboard.batch.content_hash
    monkeypatch.setattr(onboard.batch, "content_hash",
                        lambda p: hashed.append(Path(p).name) or real(p))
    assert main(args) == 0
    assert hashed == []  # both known by size and mtime: nothing read again
    st = (arch / "b.asc").stat()
    os.utime(arch / "b.asc", ns=(st.st_atime_ns, st.st_mtime_ns + 10**9))  # touched
    assert main(args) == 0
    assert hashed == ["b.asc"]
    assert "files already done (skipped)           2" in capsys.readouterr().out.split(
        "state:")[-2]


def test_a_killed_worker_does_not_end_the_batch(tmp_path: Path, monkeypatch) -> None:
    # A worker killed (OOM, a crash in C) breaks python's process pool for good; the
    # batch starts a new one, retries the files, and lists the one that kills it.
    import sys

    monkeypatch.syspath_prepend(str(Path(__file__).parent))
    import batch_crash_helper

    items = [_item(tmp_path, k) for k in range(5)]
    items.insert(2, BatchItem(tmp_path / "kill.blf", "kill", tmp_path / "k.json", 100))
    with open_executor("local:2") as pool:
        got = run_batch(items, batch_crash_helper.work, pool, BatchState(tmp_path))
        assert pool.restarts >= 1
    assert got["kill"].status == "failed" and "BrokenProcessPool" in got["kill"].reason
    assert got["kill"].attempts == 2
    assert [got[i.key].status for i in items if i.key != "kill"] == ["done"] * 5
    sys.modules.pop("batch_crash_helper", None)


def test_a_folder_of_rotated_mcap_files_is_one_recording(tmp_path: Path, rides,
                                                         capsys) -> None:
    # onboard run rotates its MCAP files: a ride spans several, and the folder is one
    # recording, classified as onboard classify FOLDER does (not file by file).
    import numpy as np

    from onboard.can.dbc import DEMO_DBC, load_dbc
    from onboard.can.mcap_format import McapRecorder
    from onboard.can.synth import ride_frames
    from onboard.simulation.ride import Leg, scenario_ride
    from onboard.vehicle import default_vehicle

    rec_dir = tmp_path / "archive" / "bike-1" / "rec"
    ride = scenario_ride(default_vehicle(), [Leg(200, "C", 10.0)], seed=2)
    frames = ride_frames(ride, load_dbc(DEMO_DBC), start_s=1777624200.0)
    rec = McapRecorder(rec_dir, max_s=8.0)
    for k in range(0, len(frames), 2000):
        rec.on_frames(frames.select(np.arange(k, min(k + 2000, len(frames)))))
    rec.stop()
    assert len(rec.files) >= 2
    shutil.copy(rides / "a.blf", tmp_path / "archive" / "bike-1" / "a.blf")
    out = tmp_path / "out"
    assert main(["onboard", "classify", str(tmp_path / "archive"), "-o", str(out),
                 "--executor", "serial", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["files"] == 2 and doc["classified"] == 2
    got = out / "rec.recording.classified.json"  # below the inputs' common folder, bike-1
    assert got.read_bytes() == _single(rec_dir, tmp_path / "alone.json")
    assert not list(out.rglob("*.mcap.classified.json"))
