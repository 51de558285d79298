"""Batch classification of an archive, ``local:2`` against one process, run as
``python bench/batch_classify.py [--files N] [--minutes M] [--cache DIR]``.

Issue 18 item 3: "a bench over 200 ten-minute 200 Hz BLF logs (generate them
with onboard simulate); goal: at least 1.6x the single-process rate with
local:2 on this 2-core machine, memory per worker bounded by one file's batch
size, and the same logs as classifying each file alone".

The logs are simulated once into ``--cache`` (default
``~/.cache/motoprofile-bench/batch``, outside the repository) and reused: each
a different road (its own seed, a C and a D leg with curves), about
``--minutes`` long at the demo bus's 200 Hz. Then, each in its own process,
the same archive is classified by ``onboard classify DIR -o OUT --executor
serial`` (the peer: one process, measured in the same run) and ``--executor
local:2``. Printed: wall time and files/min of both, the CPU time they used (so the
cores local:2 really got on a shared machine), the speed-up, the peak
resident memory of every worker (from the batch state, where each file
records its worker's peak so far) next to the peer's, and whether all logs
are byte for byte the same in both runs and as ``onboard classify FILE``
alone gives for the first file. The default (12 files) is a quick check;
``--files 200`` is the issue's figure. Timing on a shared machine is noisy:
the peer is measured in the same run for that reason.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

LEGS_PER_10_MIN = (("3000", "C", "12"), ("3000", "D", "10", "80"))


def _generate(cache: Path, n: int, minutes: float) -> list[Path]:
    cache.mkdir(parents=True, exist_ok=True)
    scale = minutes / 10.0
    files = []
    for k in range(n):
        path = cache / f"ride-{minutes:g}min-{k:04d}.blf"
        if not path.exists():
            legs = []
            for leg in LEGS_PER_10_MIN:
                legs += ["--leg", ":".join((f"{float(leg[0]) * scale:.0f}", *leg[1:]))]
            part = path.with_suffix(".part.blf")
            subprocess.run([sys.executable, "-m", "motoprofile", "onboard", "simulate",
                            "--out", str(part), *legs, "--seed", str(k), "--start-time",
                            f"2026-05-{1 + k % 28:02d}T08:{k % 60:02d}:00Z"],
                           check=True, stdout=subprocess.DEVNULL)
            part.rename(path)
        files.append(path)
    return files


def _batch(archive: Path, out: Path, executor: str) -> tuple[float, float, float, int]:
    """(wall s, CPU s of the batch and its workers, peak RSS of the batch process in MiB,
    exit code)."""
    before = os.times()
    t = time.perf_counter()
    proc = subprocess.Popen([sys.executable, "-m", "motoprofile", "onboard", "classify",
                             str(archive), "-o", str(out), "--executor", executor, "--quiet"],
                            stdout=subprocess.DEVNULL)
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - t
    # The workers are the batch process's children: their CPU time is in its usage.
    after = os.times()
    cpu = (after.children_user - before.children_user
           + after.children_system - before.children_system)
    return wall, cpu, usage.ru_maxrss / 1024.0, os.waitstatus_to_exitcode(status)


def _state(out: Path) -> list[dict]:
    return list(json.loads((out / ".motoprofile-batch.json").read_text())["files"].values())


def _worker_peaks(out: Path) -> list[float]:
    return [v["peak_rss_mib"] for v in _state(out)]


def _worker_cpu_s(out: Path) -> float:
    """CPU time the workers spent on the files (recorded per file in the state); the
    pool's workers are the fork server's children, which no one here waits for."""
    return sum(v["cpu_s"] for v in _state(out))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--files", type=int, default=12, help="logs in the archive (issue: 200)")
    ap.add_argument("--minutes", type=float, default=10.0, help="length of each log")
    ap.add_argument("--cache", type=Path,
                    default=Path.home() / ".cache" / "motoprofile-bench" / "batch",
                    help="where the simulated logs are kept between runs")
    args = ap.parse_args()
    t = time.perf_counter()
    files = _generate(args.cache, args.files, args.minutes)
    print(f"{len(files)} BLF logs of {args.minutes:g} min at 200 Hz in {args.cache} "
          f"({sum(f.stat().st_size for f in files) / 1e6:.0f} MB; "
          f"ready in {time.perf_counter() - t:.0f} s)")
    with tempfile.TemporaryDirectory() as tmp:
        archive = Path(tmp) / "archive"
        archive.mkdir()
        for f in files:
            os.symlink(f, archive / f.name)
        one, one_cpu, one_rss, rc1 = _batch(archive, Path(tmp) / "serial", "serial")
        two, two_cpu, two_rss, rc2 = _batch(archive, Path(tmp) / "local2", "local:2")
        two_cpu += _worker_cpu_s(Path(tmp) / "local2")
        n = len(files)
        print(f"serial (peer): {one:7.1f} s, {60 * n / one:6.1f} files/min, CPU {one_cpu:.1f} s "
              f"({one_cpu / one:.2f} cores), peak {one_rss:.0f} MiB (exit {rc1})")
        print(f"local:2:       {two:7.1f} s, {60 * n / two:6.1f} files/min, CPU {two_cpu:.1f} s "
              f"({two_cpu / two:.2f} cores), batch process {two_rss:.0f} MiB (exit {rc2})")
        print(f"speed-up local:2 / serial: {one / two:.2f}x (goal >= 1.6x); on a shared "
              f"machine the cores local:2 got are the limit (load average now "
              f"{os.getloadavg()[0]:.1f})")
        peaks = sorted(_worker_peaks(Path(tmp) / "local2"))
        alone_peak = max(_worker_peaks(Path(tmp) / "serial"))
        print(f"memory per worker (local:2): peak {peaks[-1]:.0f} MiB, median after a file "
              f"{peaks[len(peaks) // 2]:.0f} MiB; the one serial process: {alone_peak:.0f} MiB")
        same = all((Path(tmp) / "serial" / f"{f.name}.classified.json").read_bytes()
                   == (Path(tmp) / "local2" / f"{f.name}.classified.json").read_bytes()
                   for f in files)
        alone = Path(tmp) / "alone.json"
        subprocess.run([sys.executable, "-m", "motoprofile", "onboard", "classify",
                        str(archive / files[0].name), "-o", str(alone)], check=True,
                       stdout=subprocess.DEVNULL)
        same_alone = alone.read_bytes() == (
            Path(tmp) / "local2" / f"{files[0].name}.classified.json").read_bytes()
        print(f"identical logs serial vs local:2: {same}; first file as classified alone: "
              f"{same_alone}")
        shutil.rmtree(archive)


if __name__ == "__main__":
    main()
