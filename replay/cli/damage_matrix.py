"""``motoprofile replay damage-matrix``: damage-score matrices from the built-in model."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

DESCRIPTION = """\
Build damage-score matrices d_ij with motoprofile's built-in load model, one
kind at a time (--kind, default vertical):

vertical (thesis Tables 4.2/4.6): for every ISO 8608 class (A..H) and speed
bin (5..60 m/s) the bike rides a 200 m straight road of that class at
constant speed, for several road seeds; each load's pseudo-damage (sum of
rainflow amplitudes^beta) is taken per 1 s window, and a cell holds their
median (min and max beside). Loads: fz_front_n, fz_rear_n (tyre forces),
fs_front_n, fs_rear_n (suspension forces).

lateral (thesis Table 5.2, Eq. 5.6): curvature rows c_i = g/v_i^2 (0.3924
.. 0.0027 1/m) x speed bins, the 78 cells with v_j^2 c_i <= 1 g (the others
are null). In each the bike rides the thesis' standard curve at constant
speed (1 s from the straight to c_i, 1 s held, 1 s back) on a road of
--road-class (default A), leaning as the curve needs (quasi-steady, see
replay.loads.cornering); a cell holds the curve's damage per second the
onboard unit counts of it, because one count of the lateral histogram is a
second in a curve (replay.loads.lateral). Loads: fy_front_n, fy_rear_n
(lateral tyre forces) and the vertical ones in the curve, fz_front_n_lateral,
fz_rear_n_lateral, fs_front_n_lateral, fs_rear_n_lateral.

longitudinal: acceleration rows -1 g .. +1 g in steps of 0.2 g (braking
first) x speed bins; in each cell a standard braking or acceleration (1 s
to the acceleration, 1 s held, 1 s back, shorter where the speed would not
allow it) on a road of --road-class; a cell holds its damage per second the
onboard unit counts of it (replay.loads.longitudinal); the 0 g row is steady
riding. Loads: fx_front_n, fx_rear_n (longitudinal tyre forces) and the
vertical ones under load transfer, fz_front_n_longitudinal,
fz_rear_n_longitudinal, fs_front_n_longitudinal, fs_rear_n_longitudinal.

Cells that are not service load are null (thesis Section 2.2.1, Fig.
4.10): misuse where a load exceeds the highest load of the thesis'
representative special events (kerb, sleeper, bumper, groove of Table 2.3,
ridden by the same model; vertical loads only, or --misuse-limit); special
where a load exceeds a measured service limit (--service-limit,
--service-factor: a multiple of the load's static value, the wheel's static
vertical load for fy and fx) or the damage per second exceeds
--special-damage times that of the kind's reference cell (vertical: class B
at 10 m/s; lateral: 0.0032 1/m at 10 m/s as in Table 5.3; longitudinal:
-0.2 g at 10 m/s). Without measured limits only misuse is known. The bike's
tyres envelop the road (tandem cams with the radii of the vehicle file's
[tyre.front] / [tyre.rear]).

Writes, for every load, one file per statistic, each a
motoprofile.damage-matrix/1 document that says its statistic and kind:
OUT/<load>.median.json, OUT/<load>.min.json and OUT/<load>.max.json, and
OUT/<load>.json with the --statistic one again (default: the median) for
tools that read one matrix per load; plus OUT/matrices.png for the
vertical kind, OUT/matrices-lateral.png and OUT/matrices-longitudinal.png
for the others (needs matplotlib). The three kinds' load names differ, so
they can share one OUT. 'motoprofile fleet matrices import OUT/*.json'
stores all three statistics of every load: the fleet keeps (load,
statistic) apart (the repeated --statistic matrix is stored once) and ranks
with the median unless asked for another. --json prints what was written,
the cells and the null cells as one JSON document.
Cells are cached (by the model, its version, the kind, the settings and the
seed) so a second run is instant.
"""

EPILOG = """\
examples:
  motoprofile replay damage-matrix -o matrices/
  motoprofile replay damage-matrix --kind lateral -o matrices/
  motoprofile replay damage-matrix --kind longitudinal -o matrices/
  motoprofile fleet matrices import matrices/*.json
  motoprofile replay damage-matrix --kind lateral --road-class smooth --seeds 1 -o smooth/
  motoprofile replay damage-matrix -o matrices/ --json | jq '.files[].path'
  motoprofile replay damage-matrix --vehicle bike.toml --seeds 5 --executor local:2 -o matrices/
  motoprofile replay damage-matrix --service-limit fz_front_n=5200 \\
      --executor dask://10.0.0.5:8786 -o matrices/
  motoprofile replay damage-matrix --special-damage 15000 --misuse-limit fz_front_n=9000 \\
      -o matrices/
"""


def add_parser(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    p = sub.add_parser("damage-matrix",
                       help="damage-score matrices: vertical (Table 4.6), lateral (Table 5.2), "
                            "longitudinal",
                       description=DESCRIPTION, epilog=EPILOG,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("-o", "--output", required=True, metavar="DIR", help="output folder")
    p.add_argument("--kind", choices=("vertical", "lateral", "longitudinal"),
                   default="vertical",
                   help="which matrices: class x speed (vertical, default), curvature x speed "
                        "(lateral) or acceleration x speed (longitudinal)")
    p.add_argument("--road-class", default="A", metavar="CLASS",
                   help="ISO 8608 class A..H of the road under the lateral and longitudinal "
                        "manoeuvres, or 'smooth' for none (default: A)")
    p.add_argument("--vehicle", metavar="FILE", help="vehicle TOML (default: the shipped bike)")
    p.add_argument("--seeds", type=int, default=5, help="road seeds per cell (default: 5)")
    p.add_argument("--length-m", type=float, default=200.0,
                   help="vertical: road per cell in m (default: 200, as in the thesis)")
    p.add_argument("--beta", type=float, default=5.0, help="damage exponent (default: 5)")
    p.add_argument("--statistic", choices=("median", "min", "max"), default="median",
                   help="which statistic OUT/<load>.json holds (default: median)")
    p.add_argument("--service-factor", type=float, default=None,
                   help="service limit of a load as a multiple of its static value, where "
                        "no measured limit is given (default: none)")
    p.add_argument("--service-limit", action="append", default=[], metavar="LOAD=N",
                   help="measured upper limit of service load for a load, in N (repeatable; "
                        "above it a cell is special load, Fig. 4.10)")
    p.add_argument("--misuse-limit", action="append", default=[], metavar="LOAD=N",
                   help="permissible load in N (repeatable; above it a cell is misuse; "
                        "default: the highest load of the thesis' special events)")
    p.add_argument("--special-damage", type=float, default=None, metavar="RATIO",
                   help="a cell whose damage per second exceeds RATIO times that of the "
                        "kind's reference cell (vertical: class B at 10 m/s) is special load "
                        "(default: none; thesis Table 4.6 accepts up to 14415 as service)")
    p.add_argument("--executor", default="local",
                   help="serial, local[:N] (process pool, default: one per core) or "
                        "dask://HOST:PORT")
    p.add_argument("--cache", metavar="DIR",
                   help="cell cache (default: $MOTOPROFILE_CACHE or ~/.cache/motoprofile)")
    p.add_argument("--no-cache", action="store_true", help="simulate every cell again")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--json", action="store_true",
                   help="print one JSON document on stdout: the files written, every "
                        "matrix's cells (null outside the service range), each cell's "
                        "category (service, special, misuse) and the cache use")
    return p


def run(args: argparse.Namespace) -> int:
    from replay.executor import open_executor
    from replay.loads import load_model
    from replay.loads.matrix import MatrixSettings, build_matrix_set, loads_of
    from replay.loads.model import LoadModelError
    from replay.matrix_files import (
        default_cache_dir,
        matrix_summary,
        plot_matrices,
        plot_path,
        write_matrix_files,
    )
    from replay.progress import ProgressBar

    def limits(specs: list[str], option: str) -> dict[str, float]:
        out = {}
        for spec in specs:
            name, sep, value = spec.partition("=")
            try:
                out[name] = float(value)
            except ValueError:
                raise LoadModelError(f"{option} {spec!r}: expected LOAD=newtons") from None
            if not sep:
                raise LoadModelError(f"{option} {spec!r}: expected LOAD=newtons")
        return out

    road = args.road_class.strip()
    settings = MatrixSettings(length_m=args.length_m, seeds=args.seeds, beta=args.beta,
                              service_factor=args.service_factor,
                              service_limits_n=limits(args.service_limit, "--service-limit"),
                              misuse_limits_n=limits(args.misuse_limit, "--misuse-limit"),
                              special_damage_ratio=args.special_damage,
                              road_class=None if road.lower() == "smooth" else road.upper())
    wrong = sorted(set(settings.service_limits_n) | set(settings.misuse_limits_n)
                   - set(loads_of(args.kind)))
    if wrong:
        raise LoadModelError(f"limits for {', '.join(wrong)}, which the {args.kind} matrices do "
                             f"not have; their loads are {', '.join(loads_of(args.kind))}")
    model = load_model(args.vehicle)
    cache = None if args.no_cache else default_cache_dir(args.cache)
    bar = ProgressBar(enabled=None if not (args.quiet or args.json) else False)
    counts: dict[str, int] = {}
    with open_executor(args.executor) as ex:
        built = build_matrix_set(model, settings, executor=ex, cache_dir=cache, progress=bar,
                                 counts=counts, kind=args.kind)
    matrices = built.matrices
    out = Path(args.output)
    files = write_matrix_files(out, matrices, args.statistic)
    plot = plot_matrices(matrices, args.statistic, plot_path(out, args.kind), args.kind)
    if args.json:
        doc = _json_doc(matrices, files, plot, out, args, settings, model, cache, counts)
        for load, entry in doc["loads"].items():
            entry["categories"] = [[c or None for c in row]
                                   for row in built.categories[load].tolist()]
            limit = built.misuse_limits_n[load]
            entry["misuse_limit_n"] = limit if limit != float("inf") else None
            entry["service_limit_n"] = built.service_limits_n.get(load)
        if built.counted_s is not None:
            doc["counted_s"] = [[None if x != x else round(float(x), 4) for x in row]
                                for row in built.counted_s.tolist()]
        json.dump(doc, sys.stdout, indent=2, allow_nan=False)
        sys.stdout.write("\n")
        return 0
    print(matrix_summary(built, out, plot, args.kind))
    return 0


def _json_doc(matrices: dict[str, Any], files: list[dict[str, str]], plot: str | None,
              out: Path, args: argparse.Namespace, settings: Any, model: Any,
              cache: Path | None, counts: dict[str, int]) -> dict[str, Any]:
    """The ``--json`` document: files, cells and nulls of every matrix, settings, cache use."""
    from dataclasses import asdict

    import numpy as np

    from onboard.damage_matrix import to_json_dict
    from onboard.histograms import SPEED_BINS_MPS

    loads: dict[str, Any] = {}
    rows: list[Any] = []
    for load, by_stat in matrices.items():
        mask = by_stat["median"].service_mask()
        rows = list(by_stat["median"].rows)
        # a lateral cell outside J(i) is null by the axes, not a null cell of the rule
        outside = _outside(args.kind, mask.shape)
        row_key = "class" if args.kind == "vertical" else (
            "curvature_1pm" if args.kind == "lateral" else "accel_lon_mps2")
        loads[load] = {
            "file": str(out / f"{load}.json"),
            "files": {stat: str(out / f"{load}.{stat}.json") for stat in ("median", "min", "max")},
            "null_cells": int((~mask & ~outside).sum()),
            "nulls": [{row_key: rows[i], "speed_mps": float(SPEED_BINS_MPS[j])}
                      for i, j in zip(*np.nonzero(~mask & ~outside), strict=True)],
            "source": by_stat["median"].source,
            "values": {stat: to_json_dict(m)["values"] for stat, m in by_stat.items()},
        }
    return {
        "output": str(out),
        "statistic": args.statistic,
        "files": files,
        "plot": plot,
        "import": f"motoprofile fleet matrices import {out}/*.json",
        "kind": args.kind,
        "rows": rows,
        "speed_bins_mps": [float(v) for v in SPEED_BINS_MPS],
        "loads": loads,
        "vehicle": {"name": model.vehicle.name, "fingerprint": model.vehicle.fingerprint(),
                    "file": args.vehicle},
        "settings": {k: v for k, v in asdict(settings).items()},
        "cells": {**counts, "cache": str(cache) if cache else None},
    }


def _outside(kind: str, shape: tuple[int, ...]) -> Any:
    """The cells that are null by the axes (lateral: v^2 c > 1 g), not by the rule."""
    import numpy as np

    from onboard.histograms import lateral_valid_cells

    return ~lateral_valid_cells() if kind == "lateral" else np.zeros(shape, dtype=bool)
