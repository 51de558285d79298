"""Fuzz ``onboard classify`` with mutated CSV and CAN logs, each run under rlimits.

Issue 15: "a fuzz test of onboard classify on mutated CSV and CAN logs, each
case run in a subprocess with a time and memory limit (resource.setrlimit),
that asserts no traceback, no hang, no OOM". Every case is a valid log of a
short simulated ride (decoded CSV, BLF, ASC, candump, TRC, MCAP; issue 18: a
decoded-signal MF4 written with asammdf, and compressed logs .blf.gz, .asc.bz2,
.log.xz, .trc.zst, .mf4.gz) with one or more seeded mutations (byte flips,
cuts, duplicated or dropped lines and blocks, binary garbage, extreme or
non-numeric values, time stamps scaled or shifted by a week; a compressed log
mutated inside and then packed, or packed and then its compressed bytes
mutated); the result must be exit 0 with logs the fleet's validator accepts,
or exit 2 with exactly one line. The counts are printed and, with
MOTOPROFILE_ARTIFACTS set, written to fuzz-classify.json there.

The number of cases per format is ``MOTOPROFILE_FUZZ_CASES`` (default 4,
so it fits CI); the seed is fixed, so a failure is reproducible by its name.
"""

from __future__ import annotations

import bz2
import gzip
import importlib.util
import json
import lzma
import os
import random
import re
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

from motoprofile.cli import main
from onboard.classified_log import read_classified_log

PLAIN = (".csv", ".blf", ".asc", ".log", ".trc", ".mcap")
COMPRESSED = (".blf.gz", ".asc.bz2", ".log.xz", ".trc.zst", ".mf4.gz")
HAVE_MF4 = importlib.util.find_spec("asammdf") is not None
FORMATS = PLAIN + ((".mf4",) if HAVE_MF4 else ()) + tuple(
    c for c in COMPRESSED if HAVE_MF4 or not c.startswith(".mf4"))
#: The channel map of the MF4 seed (CANape's units).
MF4_MAP = """\
[signals.speed_mps]
channel = "VehSpd"
scale = 0.2777777777777778
unit = "km/h"
[signals.susp_front_m]
channel = "SuspTravelF"
scale = 0.001
[signals.susp_rear_m]
channel = "SuspTravelR"
scale = 0.001
[signals.lean_rad]
channel = "RollAngle"
scale = 0.017453292519943295
"""
CASES = int(os.environ.get("MOTOPROFILE_FUZZ_CASES", "4"))
_NUMBER = re.compile(rb"-?\d+(\.\d+)?([eE][-+]?\d+)?")
_EXTREMES = [b"1e300", b"-1e300", b"nan", b"inf", b"-inf", b"0", b"1e15", b"99999999999999999999",
             b"", b"-", b"0x7FFFFFFF", b"1700000000", b"1.7e18", b"\xff\xfe"]


@pytest.fixture(scope="module")
def seeds(tmp_path_factory) -> dict[str, bytes]:
    """A short ride in every format (about 25 s, a C road with a curve)."""
    d = tmp_path_factory.mktemp("seeds")
    assert main(["onboard", "simulate", "--out", str(d / "ride.blf"), "--decoded-csv",
                 str(d / "ride.csv"), "--leg", "150:C:10:40", "--start-time",
                 "2026-05-01T08:30:00Z"]) == 0
    out = {".blf": (d / "ride.blf").read_bytes(), ".csv": (d / "ride.csv").read_bytes()}
    for suffix in (".asc", ".log", ".trc", ".mcap"):
        assert main(["onboard", "simulate", "--out", str(d / f"ride{suffix}"), "--leg",
                     "150:C:10:40", "--start-time", "2026-05-01T08:30:00Z"]) == 0
        out[suffix] = (d / f"ride{suffix}").read_bytes()
    if HAVE_MF4:
        out[".mf4"] = _decoded_mf4(d / "ride.csv", d / "ride.mf4")
    return out


def _decoded_mf4(csv: Path, path: Path) -> bytes:
    """The decoded CSV as an MF4 of physical channels, each at its own rate."""
    from datetime import UTC, datetime

    import numpy as np
    from asammdf import MDF, Signal

    rows = np.loadtxt(csv, delimiter=",", skiprows=1)
    t = rows[:, 0]
    mdf = MDF(version="4.10")
    mdf.header.start_time = datetime(2026, 5, 1, 8, 30, tzinfo=UTC)
    for col, name, factor, unit, step in ((1, "VehSpd", 3.6, "km/h", 4),
                                          (2, "SuspTravelF", 1e3, "mm", 1),
                                          (3, "SuspTravelR", 1e3, "mm", 1),
                                          (4, "RollAngle", 180 / np.pi, "deg", 2)):
        mdf.append([Signal(rows[::step, col] * factor, t[::step], name=name, unit=unit)])
    mdf.save(path, overwrite=True)
    mdf.close()
    return path.read_bytes()


def compress(data: bytes, suffix: str) -> bytes:
    """``data`` packed as the compression suffix says (.gz .bz2 .xz .zst)."""
    if suffix == ".gz":
        return gzip.compress(data)
    if suffix == ".bz2":
        return bz2.compress(data)
    if suffix == ".xz":
        return lzma.compress(data)
    import zstandard

    return zstandard.ZstdCompressor().compress(data)


def mutate_case(seeds: dict[str, bytes], suffix: str, rng: random.Random
                ) -> tuple[bytes, list[str]]:
    """A mutated file of ``suffix``: a compressed one is mutated inside and packed, or
    packed and then its compressed bytes mutated (flips, cuts, garbage)."""
    inner, dot, packing = suffix.rpartition(".")
    if not inner or "." + packing not in (".gz", ".bz2", ".xz", ".zst"):
        return mutate(seeds[suffix], suffix, rng)
    if rng.random() < 0.5:
        data, done = mutate(seeds[inner], inner, rng)
        return compress(data, dot + packing), [*done, "then packed"]
    data, done = mutate(compress(seeds[inner], dot + packing), ".bin", rng)
    return data, ["packed, then", *done]


def _lines(data: bytes) -> list[bytes]:
    return data.splitlines(keepends=True)


def mutate(data: bytes, suffix: str, rng: random.Random) -> tuple[bytes, list[str]]:
    """Apply 1..3 seeded mutations; returns the bytes and what was done."""
    text = suffix in (".csv", ".asc", ".log", ".trc")
    binary_kinds = ["flip", "field"] if suffix != ".bin" else ["flip", "cut"]
    done: list[str] = []
    for _ in range(rng.randint(1, 3)):
        kind = rng.choice(["flip", "cut", "garbage", "zero", "dup-block"]
                          + (["value", "value", "lines", "time-scale", "time-gap"]
                             if text else binary_kinds))
        n = len(data)
        if n < 16:
            break
        if kind == "flip":
            b = bytearray(data)
            for _ in range(rng.randint(1, 64)):
                b[rng.randrange(n)] = rng.randrange(256)
            data = bytes(b)
        elif kind == "cut":
            data = data[:rng.randrange(n)]
        elif kind == "garbage":
            at = rng.randrange(n)
            data = data[:at] + rng.randbytes(rng.randint(1, 20_000)) + data[at:]
        elif kind == "zero":
            at = rng.randrange(n)
            data = data[:at] + bytes(min(rng.randint(1, 4096), n - at)) + data[at + 4096:]
        elif kind == "dup-block":
            a = rng.randrange(n)
            b_ = min(n, a + rng.randint(1, 50_000))
            data = data[:b_] + data[a:b_] + data[b_:]
        elif kind == "field":  # an 8-byte field (a time stamp, a length) set to an extreme
            at = rng.randrange(max(1, n - 8))
            data = data[:at] + rng.choice([b"\xff" * 8, b"\x00" * 8, b"\x7f" + b"\xff" * 7]) \
                + data[at + 8:]
        elif kind == "value":
            lines = _lines(data)
            for _ in range(rng.randint(1, 5)):
                i = rng.randrange(len(lines))
                nums = list(_NUMBER.finditer(lines[i]))
                if nums:
                    m = rng.choice(nums)
                    lines[i] = lines[i][:m.start()] + rng.choice(_EXTREMES) + lines[i][m.end():]
            data = b"".join(lines)
        elif kind == "lines":
            lines = _lines(data)
            for _ in range(rng.randint(1, 20)):
                i = rng.randrange(len(lines))
                op = rng.choice(["drop", "dup", "swap"])
                if op == "drop":
                    del lines[i]
                elif op == "dup":
                    lines.insert(i, lines[i])
                else:
                    j = rng.randrange(len(lines))
                    lines[i], lines[j] = lines[j], lines[i]
                if len(lines) < 3:
                    break
            data = b"".join(lines)
        elif kind in ("time-scale", "time-gap"):
            data = _retime(data, suffix, kind, rng)
        done.append(kind)
    return data, done


def _retime(data: bytes, suffix: str, kind: str, rng: random.Random) -> bytes:
    """Scale every time stamp (a wrong unit) or shift the second half (a parked week)."""
    lines = _lines(data)
    factor = rng.choice([1e3, 1e6, 1e-3])
    shift = rng.choice([7 * 86400.0, 1e7, -5000.0])
    half = len(lines) // 2
    out = []
    for i, line in enumerate(lines):
        if suffix == ".csv" and i == 0:
            out.append(line)
            continue
        field = 0 if suffix in (".csv", ".asc") else None
        if suffix == ".log":  # "(1777624200.000000) vcan0 123#..."
            m = re.match(rb"\((\d+\.\d+)\)", line)
            span = m.span(1) if m else None
        elif suffix == ".trc":  # "      1         0.200 DT  1     0100 Rx -  8 ..."
            m = re.match(rb"\s*\d+\)?\s+(\d+\.\d+)", line)
            span = m.span(1) if m else None
        else:
            m = re.match(rb"\s*(-?\d+\.\d+)", line) if field == 0 else None
            span = m.span(1) if m else None
        if span is None:
            out.append(line)
            continue
        t = float(line[span[0]:span[1]])
        t = t * factor if kind == "time-scale" else (t + shift if i >= half else t)
        out.append(line[:span[0]] + repr(t).encode() + line[span[1]:])
    return b"".join(out)


def _cases() -> list[tuple[str, int]]:
    return [(suffix, k) for suffix in FORMATS for k in range(CASES)]


@pytest.mark.slow
@pytest.mark.timeout(3600)
def test_mutated_logs_never_crash_hang_or_exhaust_memory(seeds, tmp_path: Path, limited) -> None:
    def one(case: tuple[str, int]) -> dict:
        suffix, k = case
        rng = random.Random(f"{suffix}-{k}")
        data, done = mutate_case(seeds, suffix, rng)
        d = tmp_path / f"{suffix[1:]}-{k}"
        d.mkdir()
        src = d / f"ride{suffix}"
        src.write_bytes(data)
        extra = []
        if ".mf4" in suffix:
            (d / "map.toml").write_text(MF4_MAP)
            extra = ["--signals", str(d / "map.toml")]
        got = limited(["onboard", "classify", str(src), "-o", str(d / "out.json"), "--json",
                       *extra], cwd=d)
        valid = True
        if got.returncode == 0:
            try:
                outputs = [r["output"] for r in json.loads(got.stdout)["rides"]]
                for path in outputs:
                    read_classified_log(path)
            except Exception as exc:  # any failure here is a finding of the fuzz test
                valid = False
                got = type(got)(got.returncode, got.stdout, got.stderr + f"\ninvalid: {exc}")
        return {"case": f"{suffix}-{k}", "mutations": done, "rc": got.returncode,
                "clean": got.clean and valid, "traceback": got.traceback, "hung": got.hung,
                "oom": got.out_of_memory, "why": "" if got.clean and valid else got.why()}

    with ThreadPoolExecutor(max_workers=2) as pool:
        results = list(pool.map(one, _cases()))
    summary = {
        "tried": len(results),
        "clean": sum(r["clean"] for r in results),
        "exit_0": sum(r["rc"] == 0 for r in results),
        "exit_2": sum(r["rc"] == 2 for r in results),
        "tracebacks": sum(r["traceback"] for r in results),
        "hangs": sum(r["hung"] for r in results),
        "oom": sum(r["oom"] for r in results),
    }
    print(f"\nfuzz onboard classify: {json.dumps(summary)}")
    artifacts = os.environ.get("MOTOPROFILE_ARTIFACTS")
    if artifacts and Path(artifacts).is_dir():
        (Path(artifacts) / "fuzz-classify.json").write_text(
            json.dumps({"summary": summary, "cases": results}, indent=1))
    bad = [r for r in results if not r["clean"]]
    assert not bad, "\n\n".join(f"{r['case']} {r['mutations']}: {r['why']}" for r in bad[:5])
