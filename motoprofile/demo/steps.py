"""The demo's steps, each a call of the library a user's command makes (no command lines).

Every function here does what one ``motoprofile`` command does, through the
function that command calls, and prints what that command prints:

=========================  ====================================================
step                       the command it stands for, and the library it calls
=========================  ====================================================
:func:`fleet_service`      ``fleet serve``: a real uvicorn child process
:class:`Tokens`            ``fleet token create`` (:func:`fleet.services.auth.create_token`)
:func:`damage_matrices`    ``replay damage-matrix`` (:mod:`replay.loads.matrix`,
                           :mod:`replay.matrix_files`)
:func:`upload_matrices`    ``fleet matrices import``, over HTTP (``PUT /v1/damage-matrices``)
:func:`upload_spool`       ``onboard upload`` (:class:`onboard.uploader.Uploader`, HTTP)
:func:`customer_track`     ``replay track --fleet`` (:mod:`replay.fleet_client`,
                           :mod:`replay.track`, :mod:`replay.run`)
:func:`track_loads`        ``replay simulate`` (:mod:`replay.track_loads`)
:func:`classify_loads`     ``onboard classify`` of a decoded CSV (:mod:`onboard.file_rides`)
:func:`equivalent_track`   ``replay equivalent --track`` (:mod:`replay.equivalent_run`)
=========================  ====================================================

The fleet stays a separate process and everything the demo sends it goes over
HTTP, as from a user's machines. Imports the standard library; httpx,
:mod:`onboard`, :mod:`fleet` and :mod:`replay` inside the functions.
"""

from __future__ import annotations

import contextlib
import json
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

__all__ = ["KIND_LOADS", "LOADS", "Tokens", "classify_loads", "customer_track",
           "damage_matrices", "equivalent_track", "fleet_service", "track_loads",
           "upload_matrices", "upload_spool"]

#: The loads the demo stores and ranks, per kind of matrix; the first of each kind names
#: the kind's design-relevant customer.
KIND_LOADS: dict[str, tuple[str, ...]] = {
    "vertical": ("fz_front_n", "fz_rear_n", "fs_front_n", "fs_rear_n"),
    "lateral": ("fy_front_n", "fy_rear_n"),
    "longitudinal": ("fx_front_n", "fx_rear_n"),
}
LOADS = tuple(load for loads in KIND_LOADS.values() for load in loads)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@contextlib.contextmanager
def fleet_service(data_dir: Path, log_path: Path) -> Iterator[tuple[str, str]]:
    """``motoprofile fleet serve`` on SQLite in ``data_dir`` as a child process (its output
    to ``log_path``) until the block ends; yields its URL and database URL."""
    import httpx

    data_dir.mkdir(parents=True, exist_ok=True)
    port = _free_port()
    url = f"http://127.0.0.1:{port}"
    db = f"sqlite:///{data_dir / 'fleet.db'}"
    with open(log_path, "w") as log:
        # one worker: a handful of bikes, and each worker start costs seconds (more on
        # the emulated CPU of vcan-vm)
        proc = subprocess.Popen([sys.executable, "-m", "motoprofile", "fleet", "serve",
                                 "--database", db, "--host", "127.0.0.1", "--port", str(port),
                                 "--workers", "1"],
                                stdout=log, stderr=subprocess.STDOUT)
        try:
            deadline = time.monotonic() + 300  # generous: an emulated CPU starts it slowly
            while True:
                with contextlib.suppress(httpx.HTTPError):
                    if httpx.get(f"{url}/v1/health", timeout=2).status_code == 200:
                        break
                if proc.poll() is not None or time.monotonic() > deadline:
                    raise RuntimeError(f"the fleet service did not start; see {log_path}")
                time.sleep(0.3)
            yield url, db
        finally:
            proc.terminate()
            try:
                proc.wait(10)
            except subprocess.TimeoutExpired:
                proc.kill()


class Tokens:
    """``motoprofile fleet token create`` on the fleet's database (migrated first, as
    the command does); a context manager that closes the database at the end."""

    def __init__(self, database_url: str) -> None:
        from fleet.db.engine import Database
        from fleet.db.migrate import upgrade
        from fleet.settings import Settings

        self._db = Database(Settings.from_env(database_url=database_url))
        try:
            upgrade(self._db)
        except BaseException:
            self._db.dispose()
            raise

    def create(self, scope: str, vehicle_id: str | None = None) -> str:
        """A new token of ``scope`` (``vehicle`` ones for ``vehicle_id``)."""
        from fleet.services.auth import create_token

        return create_token(self._db, scope, vehicle_id).token

    def __enter__(self) -> Tokens:
        return self

    def __exit__(self, *exc: object) -> None:
        self._db.dispose()


def damage_matrices(out: Path, kind: str, seeds: int, executor: str) -> None:
    """``replay damage-matrix --kind KIND -o OUT --seeds N --executor SPEC``: the built-in
    model's matrices of one kind (cells cached), their files and plot; prints its line."""
    from replay.executor import open_executor
    from replay.loads import load_model
    from replay.loads.matrix import MatrixSettings, build_matrix_set
    from replay.matrix_files import (
        default_cache_dir,
        matrix_summary,
        plot_matrices,
        plot_path,
        write_matrix_files,
    )
    from replay.progress import ProgressBar

    model = load_model(None)
    with open_executor(executor) as ex:
        built = build_matrix_set(model, MatrixSettings(seeds=seeds), executor=ex,
                                 cache_dir=default_cache_dir(), progress=ProgressBar(),
                                 counts={}, kind=kind)
    write_matrix_files(out, built.matrices, "median")
    plot = plot_matrices(built.matrices, "median", plot_path(out, kind), kind)
    print(matrix_summary(built, out, plot, kind))


def upload_matrices(url: str, token: str, matrices: Path, loads: tuple[str, ...]) -> None:
    """``PUT /v1/damage-matrices/{load}`` of ``matrices/<load>.json`` for every load."""
    import httpx

    for load in loads:
        doc = json.loads((matrices / f"{load}.json").read_text())
        r = httpx.put(f"{url}/v1/damage-matrices/{load}", json=doc,
                      headers={"Authorization": f"Bearer {token}"}, timeout=30)
        r.raise_for_status()


def upload_spool(url: str, token: str, spool: Path) -> int:
    """``onboard upload --fleet URL SPOOL``: every spooled log over HTTP; prints the
    report; returns the command's status (1 when logs are left in the spool)."""
    from onboard.spool import Spool
    from onboard.uploader import Uploader, UploadPolicy

    with Uploader(url, token, UploadPolicy(max_attempts=8, max_delay_s=300.0,
                                           base_delay_s=1.0)) as up:
        report = up.upload_spool(Spool(spool))
    for line in report.lines():
        print(line)
    return 1 if report.left_in_spool else 0


def customer_track(url: str, token: str, vehicle_id: str, out: Path) -> Path:
    """``replay track --fleet URL --customer ID --seeds 1 -o OUT --force``: the customer's
    profile from the fleet, laid out as a track, every file of seed 0 and the three
    riders of Table 4.5; prints its report; returns the seed's folder."""
    from replay.fleet_client import fetch_profile
    from replay.plots import require_matplotlib
    from replay.progress import ProgressBar
    from replay.riders import resolve_rider
    from replay.run import DEFAULT_RIDERS, TrackOptions, check_output_dir, track_report, write_track
    from replay.track import track_from_profile

    check_output_dir(out, True)
    riders = [resolve_rider(r) for r in DEFAULT_RIDERS]
    options = TrackOptions()
    require_matplotlib()
    track = track_from_profile(fetch_profile(url, vehicle_id, token))
    for text in track.warnings:
        print(f"motoprofile: warning: {text}", file=sys.stderr)
    summary = write_track(track, riders, [0], out, options, force=True,
                          source={"kind": "fleet", "url": url, "vehicle_id": vehicle_id},
                          progress=ProgressBar(enabled=False))
    for line in track_report(track, riders, summary, out):
        print(line)
    return sorted(out.glob("seed-*"))[0]


def track_loads(road: Path, speed: Path, output: Path, fs_hz: float) -> None:
    """``replay simulate ROAD --speed SPEED -o OUTPUT --fs-hz F``; prints its line."""
    from replay.track_loads import simulate_track

    print(simulate_track(road, speed, output, fs_hz=fs_hz).summary())


def classify_loads(loads_csv: Path, output: Path) -> None:
    """``onboard classify LOADS.csv -o OUTPUT`` with the command's defaults: the simulated
    ride classified back (thesis Table 4.9), written as one classified log."""
    import dataclasses
    import math

    from onboard.classified_log import write_classified_log
    from onboard.errors import InputError
    from onboard.file_rides import classify_decoded_csv
    from onboard.limits import CLASSIFY_WINDOW_S, CURVE_ENTER_DEG, CURVE_EXIT_DEG
    from onboard.outfiles import check_output
    from onboard.pipeline import RideSettings, curve_config_for
    from onboard.roughness import RoughnessConfig
    from onboard.vehicle import default_vehicle

    vehicle = default_vehicle()
    # onboard classify's defaults, from the one place its parser takes them
    curves = dataclasses.replace(curve_config_for(vehicle),
                                 enter_lean_rad=math.radians(CURVE_ENTER_DEG),
                                 exit_lean_rad=math.radians(CURVE_EXIT_DEG))
    settings = RideSettings(roughness=RoughnessConfig(window_s=CLASSIFY_WINDOW_S), curves=curves)
    out = check_output(output, "-o", [loads_csv])
    rides = classify_decoded_csv(loads_csv, vehicle, settings)
    if len(rides) != 1:
        raise InputError(f"{loads_csv}: {len(rides)} rides where the simulation rode one")
    write_classified_log(out, rides[0])


def equivalent_track(loads_csv: Path, road: Path, output: Path, json_path: Path) -> dict[str, Any]:
    """``replay equivalent --track LOADS@ROAD --segment-m 15 --p 0.9 -o OUTPUT --json
    --time-limit-s 60``: the damage-equivalent short track written and verified; its
    JSON document written to ``json_path`` and returned."""
    from onboard.outfiles import atomic_write_bytes
    from replay.equivalent_run import (
        EquivalentOptions,
        check_options,
        check_speeds,
        read_tracks,
        solve_equivalent,
    )

    opts = EquivalentOptions(segment_m=15.0, time_limit_s=60.0, output=str(output))
    check_options(opts)
    table, rides, roads, files = read_tracks([f"{loads_csv}@{road}"], opts.segment_m,
                                             opts.beta)
    check_speeds(opts, rides, files)
    promise = dict.fromkeys(table.loads, 0.9)
    _sel, doc = solve_equivalent(table, promise, opts, rides=rides, roads=roads, files=files)
    atomic_write_bytes(json_path, (json.dumps(doc, indent=2, allow_nan=False) + "\n").encode())
    return doc
