"""``motoprofile replay export-rpc``: load columns of a CSV as an RPC III time history."""

from __future__ import annotations

import argparse
import sys

__all__ = ["add_parser", "run"]

_LOAD_SUFFIXES = ("_n", "_nm", "_kn", "_knm")

DESCRIPTION = """\
Write columns of a CSV (by default every load column: names ending in _n,
_nm, _kn, _knm, as 'replay simulate' writes them) as an RPC III time-history
file for a test rig or a durability tool (MTS RPC, nCode, TecWare, ...): one
channel per column, named after the column (DESC.CHAN_n) with the unit its
name states (UNITS.CHAN_n: _n -> N, _nm -> N m, _kn -> kN, _m -> m, _mps ->
m/s, ...). The time step comes from t_s. Rows whose t_s steps are not all
equal (within 1e-6 of the step) are resampled linearly to the median step
(or to --dt-s), and the command says so.

Values are stored as 16-bit integers with SCALE.CHAN_n = max|x| / 32752, so
each value is within half a quantisation step (SCALE / 2) of the CSV's.
"""

EPILOG = """\
examples:
  motoprofile replay export-rpc loads.csv -o drive.rsp
  motoprofile replay export-rpc loads.csv -o front.rsp --signal fz_front_n --signal fx_front_n
"""


def add_parser(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    p = sub.add_parser("export-rpc", help="load columns of a CSV as an RPC III file for a rig",
                       description=DESCRIPTION, epilog=EPILOG,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("input", metavar="INPUT.csv", help="CSV with a t_s column (seconds)")
    p.add_argument("-o", "--output", required=True, metavar="F.rsp",
                   help="RPC III file to write (.rsp for responses by MTS convention)")
    p.add_argument("--signal", action="append", metavar="COL",
                   help="column to export (repeat for several; default: every load column)")
    p.add_argument("--dt-s", type=float, metavar="DT",
                   help="resample to this time step in s (default: t_s's own step if equal, "
                        "else its median step)")
    p.add_argument("--time-type", choices=("response", "drive"), default="response",
                   help="TIME_TYPE of the file (default: response)")
    p.add_argument("--json", action="store_true",
                   help='print one JSON document: {"path", "delta_t_s", "samples", '
                        '"resampled", "channels": [{"name", "unit", "scale"}]}')
    return p


def _uniform(t, name: str):
    """The time step of ``t`` and whether it had to be resampled."""
    import numpy as np

    from replay.errors import ReplayError

    if len(t) < 2:
        raise ReplayError(f"{name}: t_s needs at least two rows for a time step")
    if not np.isfinite(t).all():
        raise ReplayError(f"{name}: t_s has empty or NaN cells")
    steps = np.diff(t)
    if not (steps > 0).all():
        k = int(np.flatnonzero(steps <= 0)[0])
        raise ReplayError(f"{name}: t_s does not increase at row {k + 2} "
                          f"({t[k]:g} then {t[k + 1]:g} s)")
    dt = (t[-1] - t[0]) / (len(t) - 1)
    # 12 significant digits: the CSV's decimal step without the float noise of differences.
    if np.max(np.abs(steps - dt)) <= 1e-6 * dt:
        return float(f"{dt:.12g}"), False
    return float(f"{np.median(steps):.12g}"), True


def run(args: argparse.Namespace) -> int:
    import numpy as np

    from onboard.csvio import read_csv_columns
    from onboard.durability import column_unit
    from onboard.outfiles import print_json
    from replay.errors import ReplayError
    from replay.rpc3 import RpcChannel, write_rpc3

    cols = read_csv_columns(args.input, required=["t_s", *(args.signal or [])])
    names = list(dict.fromkeys(args.signal or [
        c for c in cols if c.lower().endswith(_LOAD_SUFFIXES)]))
    if not names:
        raise ReplayError(f"{args.input}: no load column (names ending in _n, _nm, _kn, _knm); "
                          f"name columns with --signal, the header has {list(cols)}")
    t = cols["t_s"]
    dt, resample = _uniform(t, args.input)
    if args.dt_s is not None:
        if not (np.isfinite(args.dt_s) and 0 < args.dt_s <= t[-1] - t[0]):
            raise ReplayError(f"--dt-s must be > 0 s and at most the file's span, not "
                              f"{args.dt_s:g}")
        resample = resample or abs(args.dt_s - dt) > 1e-9 * dt
        dt = float(args.dt_s)
    values = {n: cols[n] for n in names}
    for n, x in values.items():
        if not np.isfinite(x).all():
            k = int(np.flatnonzero(~np.isfinite(x))[0])
            raise ReplayError(f"{args.input}: column {n} is empty or NaN at row {k + 2}; "
                              "an RPC III file needs a value in every row")
    if resample:
        grid = t[0] + dt * np.arange(int(np.floor((t[-1] - t[0]) / dt + 1e-9)) + 1)
        values = {n: np.interp(grid, t, x) for n, x in values.items()}
        steps = np.diff(t)
        why = ("t_s steps are not equal" if np.ptp(steps) > 1e-6 * dt else "--dt-s given")
        print(f"motoprofile: note: {why} ({np.min(steps):.6g} to {np.max(steps):.6g} s); "
              f"resampled linearly to {dt:.6g} s ({len(grid)} rows)", file=sys.stderr)
    channels = [RpcChannel(n, column_unit(n) or "", values[n]) for n in names]
    written = write_rpc3(args.output, channels, dt, operation="motoprofile replay export-rpc",
                         time_type=args.time_type.upper())
    if args.json:
        print_json({"path": str(written.path), "delta_t_s": written.delta_t_s,
                    "samples": written.samples, "resampled": resample,
                    "channels": [{"name": c.name, "unit": c.unit, "scale": s}
                                 for c, s in zip(channels, written.scales, strict=True)]})
        return 0
    print(f"wrote {written.path}: {len(channels)} channels x {written.samples} samples, "
          f"time step {written.delta_t_s:g} s{' (resampled)' if resample else ''}")
    for c, s in zip(channels, written.scales, strict=True):
        print(f"  {c.name:<16} {c.unit or '-':<5} resolution {s:.4g} {c.unit}".rstrip())
    return 0
