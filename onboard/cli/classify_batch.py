"""The batch form of ``onboard classify``: an archive in, one classified log per file out.

``onboard classify DIR_OR_GLOB... -o OUTDIR`` lands here (see
:func:`onboard.cli.classify.is_batch`). Every file is classified alone by
:func:`classify_item`, exactly as ``onboard classify FILE`` would (the same
code, :mod:`onboard.cli._classify`, so the same logs; this module does not
import the command's module), on the executor of ``--executor``; the state,
progress and summary are :mod:`onboard.batch`'s. Outputs mirror the input
tree: ``archive/bike-7/0501.blf.gz`` -> ``OUTDIR/bike-7/0501.blf.gz.classified.json``
(several rides: ``...classified.ride-1.json``, ...); a folder of ``onboard run``
``.mcap`` files is one recording: ``archive/bike-7/rec`` ->
``OUTDIR/bike-7/rec.recording.classified.json``.

With ``--fleet URL --token-file F`` every new log that moves goes into the
spool ``OUTDIR/spool`` and the live unit's :class:`onboard.uploader.
BackgroundUploader` sends it while the batch goes on; what is not sent at the
end waits there for ``onboard upload --spool OUTDIR/spool``.
"""

from __future__ import annotations

import argparse
import functools
import json
import sys
import time
from pathlib import Path
from typing import Any

from onboard.batch import (
    BatchItem,
    BatchOutcome,
    BatchState,
    Progress,
    classify_error,
    find_inputs,
    input_stat,
    open_executor,
    peak_rss_mib,
    run_batch,
    settings_digest,
    summary_table,
)
from onboard.cli._classify import check_rates, classify_input, curve_config, write_rides
from onboard.errors import ConfigError, OnboardError

__all__ = ["classify_item", "run_batch_command"]

#: The options that shape a log (with the files they name, by content).
_SHAPING = ("fs_hz", "max_gap_s", "ride_gap_s", "window_s", "curve_enter_deg",
            "curve_exit_deg", "vehicle_id", "decoder", "channel", "format")


#: What every worker needs: imported once by the pool's fork server.
_PRELOAD = ("onboard.cli._classify", "onboard.pipeline", "onboard.can.files",
            "onboard.can.session", "onboard.can.formats", "onboard.decoded_csv")


def _output_for(path: Path, root: Path, outdir: Path) -> Path:
    kind = ".recording" if path.is_dir() else ""
    return outdir / path.parent.relative_to(root) / f"{path.name}{kind}.classified.json"


def classify_item(item: BatchItem, args: argparse.Namespace) -> BatchOutcome:
    """Classify one file of the batch as ``onboard classify FILE -o OUTPUT`` does.

    A file refused for its content (an :class:`OnboardError`) is a failed
    outcome with the one-line reason; anything else propagates (the batch
    retries the file, then lists it).
    """
    from onboard.cli._common import load_vehicle_argument

    t0 = time.monotonic()
    c0 = time.process_time()
    try:
        vehicle = load_vehicle_argument(args)
        rides, notes = classify_input(item.path, args, vehicle, None)
        item.output.parent.mkdir(parents=True, exist_ok=True)
        written = write_rides(rides, item.output, [item.path],
                              table=args.format == "parquet")
    except OnboardError as exc:
        return BatchOutcome(str(item.path), "failed", reason=_reason(exc, item.path),
                            seconds_taken=time.monotonic() - t0,
                            cpu_s=time.process_time() - c0, peak_rss_mib=peak_rss_mib())
    logs = [log for log, _, _ in written]
    return BatchOutcome(
        str(item.path), "done", outputs=[str(p) for _, p, _ in written], rides=len(logs),
        duration_s=sum(log.duration_s for log in logs),
        distance_m=sum(log.distance_m for log in logs),
        rejected_frames=sum(sum(log.rejected_frames.values()) for log in logs),
        notes=notes, seconds_taken=time.monotonic() - t0, cpu_s=time.process_time() - c0,
        peak_rss_mib=peak_rss_mib())


def _reason(exc: BaseException, path: Path) -> str:
    """The one-line reason, without the file's name in front (the summary names it)."""
    why = classify_error(exc)
    for name in (str(path), path.name):
        if why.startswith(name + ": "):
            return why[len(name) + 2:]
    return why


def _check(args: argparse.Namespace) -> Path:
    """Refuse what a batch cannot do before any work; returns OUTDIR (made if missing)."""
    from onboard.cli._common import check_vehicle_id, load_vehicle_argument

    if args.format == "parquet":
        from onboard.tables import pyarrow_or_error

        pyarrow_or_error("--format parquet")
    for option, value in (("--plot", args.plot), ("--start-time", args.start_time)):
        if value:
            raise ConfigError(f"{option}: classify one file at a time for that; a batch "
                              "takes each file's own start time and draws no plots")
    if not args.output:
        raise ConfigError("a batch needs -o OUTDIR, the folder for the classified logs "
                          "(made if missing)")
    out = Path(args.output)
    if out.exists() and not out.is_dir():
        raise ConfigError(f"-o {out}: is a file; a batch writes into a folder (give a "
                          "folder name)")
    if not out.exists():
        if not out.absolute().parent.is_dir():
            raise ConfigError(f"-o {out}: its parent folder does not exist")
        out.mkdir()
    if (args.fleet is None) != (args.token_file is None):
        raise ConfigError("--fleet and --token-file go together: the fleet needs the "
                          "vehicle's token (motoprofile fleet token create --scope vehicle)")
    if args.fleet:
        from onboard.uploader import check_fleet_url

        check_fleet_url(args.fleet, args.insecure_http)
    check_vehicle_id(args.vehicle_id)
    check_rates(args)
    curve_config(args, load_vehicle_argument(args))
    return out


def run_batch_command(args: argparse.Namespace) -> int:
    """``onboard classify`` over an archive; exit 0 when every file is done, 1 when some
    failed (listed in the summary), 2 for a command that cannot run."""
    outdir = _check(args)
    files, root = find_inputs(args.input)
    inside = outdir.resolve()
    files = [f for f in files if inside not in f.parents]
    digest = settings_digest({k: getattr(args, k) for k in _SHAPING},
                             [f for f in (args.vehicle, args.dbc, args.signals) if f])
    state = BatchState(outdir)
    todo: list[BatchItem] = []
    skipped = duplicates = 0
    seen: set[str] = set()
    for f in files:
        key = f"{state.file_hash(f)}-{digest}"
        if key in seen:
            duplicates += 1
            continue
        seen.add(key)
        if state.done(key) is not None:
            skipped += 1
            continue
        todo.append(BatchItem(f, key, _output_for(f, root, outdir), input_stat(f)[0]))
    state.save_if_changed()
    progress = Progress(len(todo), sum(i.size_bytes for i in todo),
                        enabled=not args.quiet and not args.json)
    uploader, spool = _uploader(args, outdir)

    def on_done(item: BatchItem, outcome: BatchOutcome) -> None:
        progress.advance(item.size_bytes, outcome.duration_s / 3600, outcome.status != "done")
        if spool is not None and outcome.status == "done":
            _spool(spool, outcome)
            if uploader is not None:
                uploader.wake()

    try:
        with open_executor(args.executor or "local:1", preload=_PRELOAD) as executor:
            if uploader is not None:
                uploader.start()  # after the pool's workers exist: no fork with a thread
            work = functools.partial(classify_item, args=args)
            results = run_batch(todo, work, executor, state, on_done=on_done,
                                max_in_flight=2 * getattr(executor, "workers", 8))
    finally:
        progress.close()
        left = uploader.stop(15.0) if uploader is not None else None
    outcomes = [results[i.key] for i in todo if i.key in results]
    failed = [o for o in outcomes if o.status == "failed"]
    if args.json:
        doc: dict[str, Any] = {
            "output": str(outdir), "files": len(files), "classified": len(outcomes) - len(failed),
            "skipped": skipped, "duplicates": duplicates, "failed": len(failed),
            "outcomes": [vars(o) for o in outcomes]}
        if uploader is not None:
            doc["upload"] = {"fleet": args.fleet, "uploaded": uploader.uploaded,
                             "already_stored": uploader.already_stored,
                             "quarantined": [{"log_id": i, "reason": r}
                                             for i, r in uploader.quarantined],
                             "left_in_spool": left, "error": uploader.error}
        json.dump(doc, sys.stdout, indent=2, allow_nan=False)
        sys.stdout.write("\n")
    else:
        for line in summary_table(outcomes, skipped):
            print(line)
        if duplicates:
            print(f"{duplicates} file(s) with the same content as another: classified once")
        if uploader is not None:
            print(f"uploaded {len(uploader.uploaded)} log(s) to {args.fleet}, "
                  f"{len(uploader.already_stored)} already stored, {left} left in "
                  f"{outdir / 'spool'}" + (f"; upload stopped: {uploader.error}"
                                           if uploader.error else ""))
        print(f"state: {state.path} (a second run skips what is done, retries what failed)")
    sys.stdout.flush()
    return 1 if failed else 0


def _uploader(args: argparse.Namespace, outdir: Path) -> tuple[Any, Any]:
    if not args.fleet:
        return None, None
    from onboard.spool import Spool
    from onboard.uploader import BackgroundUploader, read_token_file

    token = read_token_file(args.token_file)
    spool = Spool(outdir / "spool")
    notice = (lambda _msg: None) if args.quiet else (
        lambda msg: print(f"\nupload: {msg}", file=sys.stderr))
    return BackgroundUploader(spool, args.fleet, token, poll_s=30.0, notice=notice,
                              insecure_http=args.insecure_http), spool


def _spool(spool: Any, outcome: BatchOutcome) -> None:
    """Every log of a done file that moves, into the spool (as the live unit spools)."""
    from onboard.classified_log import read_classified_log
    from onboard.resample import STANDSTILL_MPS

    for path in outcome.outputs:
        log = read_classified_log(path)
        if any(r.speed_mps is not None and r.speed_mps >= STANDSTILL_MPS for r in log.seconds):
            spool.put(log)
