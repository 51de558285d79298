"""``motoprofile onboard damage``: pseudo-damage of every load column of a CSV.

With ``--sn-curve PART.toml`` also the Miner damage by three rules and, with
``--target-km`` or ``--target-h``, the damage at that target and the life.
"""

from __future__ import annotations

import argparse
import math
import sys
from typing import Any

import numpy as np

from onboard.cli.rainflow import about_column, add_counting_options, json_number, read_columns
from onboard.outfiles import print_json

__all__ = ["add_parser", "run"]

_LOAD_SUFFIXES = ("_n", "_nm", "_kn", "_knm")

_SN_HELP = """\
life of a part (--sn-curve PART.toml):
  The part file has [sn_curve] amplitude_at_knee (S_D, in the load's unit),
  cycles_at_knee (N_D) and slope (k), optionally slope_after_knee (k2),
  mean_stress_sensitivity (M) and unit (e.g. "N"; refused if it is not the
  load's unit). Cycles to failure N = N_D (S_a / S_D)^-k at amplitude S_a;
  Miner damage D = sum n_i / N_i (n_i = 1 per cycle, 0.5 per half cycle):
    elementary  the same slope below S_D
    original    no damage below S_D
    haibach     slope 2k - 1 below S_D (or slope_after_knee)
  With M > 0 each cycle's amplitude is first transformed to R = -1 (FKM).
  --target-km KM extrapolates D (Miner-Haibach) from the ride's distance
  (speed_mps integrated over t_s, or the span of s_m) to KM and gives the
  life in km where D reaches 1; --target-h does the same with hours of t_s.
  --sn-curve example uses the shipped illustrative part for fz_front_n
  (onboard/data/example-part.toml in the package; copy it to start your own).
"""


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Register ``damage``."""
    p = subparsers.add_parser(
        "damage",
        help="pseudo-damage and damage-equivalent amplitude of load columns",
        description=(
            "Pseudo-damage d = sum n_i L_i^beta (four-point rainflow amplitudes L_i,\n"
            "n_i = 1 per cycle, 0.5 per half cycle) of each load column of a CSV file,\n"
            "and the damage-equivalent amplitude L_a = (d / N_a)^(1/beta): the constant\n"
            "amplitude that does the same damage in N_a cycles (thesis Eq. 3.3).\n"
            "Without --signal every column whose name ends in _n, _nm, _kn or _knm\n"
            "(forces and moments) is a load."
        ),
        epilog=(
            "units: d is in (column unit)^beta, L_a in the column's unit; d compares\n"
            "load histories, it is not a life.\n\n"
            + _SN_HELP
            + "\nexamples:\n  motoprofile onboard damage loads.csv --json\n"
            "  motoprofile onboard damage loads.csv --signal fz_front_n --n-equivalent 2e6\n"
            "  motoprofile onboard damage loads.csv --signal fz_front_n \\\n"
            "      --sn-curve example --target-km 50000\n"
            "  motoprofile onboard damage loads.csv --signal fz_front_n --sn-curve part.toml \\\n"
            "      --target-km 50000 --spectrum spectrum.png\n"
        ),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("input", metavar="INPUT.csv", help="CSV file with a header row")
    p.add_argument(
        "--signal",
        action="append",
        metavar="COLUMN",
        help="load column (repeat for several; default: every *_n, *_nm, *_kn, *_knm column)",
    )
    add_counting_options(p)
    p.add_argument(
        "--n-equivalent",
        type=float,
        default=1e6,
        metavar="N_A",
        help="cycle number N_a of the damage-equivalent amplitude (default: 1e6)",
    )
    p.add_argument(
        "--sn-curve",
        metavar="PART.toml",
        help="part file with an [sn_curve] table: adds the Miner damage by the elementary, "
        "original and Haibach rules ('example': the shipped illustrative part)",
    )
    target = p.add_mutually_exclusive_group()
    target.add_argument(
        "--target-km",
        type=float,
        metavar="KM",
        help="design distance: damage extrapolated to KM and the life in km (needs "
        "--sn-curve and speed_mps or s_m)",
    )
    target.add_argument(
        "--target-h",
        type=float,
        metavar="H",
        help="design time: damage extrapolated to H hours and the life in h (needs "
        "--sn-curve and t_s)",
    )
    p.add_argument(
        "--spectrum",
        metavar="FILE",
        help="write the load spectrum (cumulative amplitudes, extrapolated to the target if "
        "given): .png with the damage-equivalent amplitude L_a for N_a, or .csv with "
        "signal,amplitude,cumulative_cycles",
    )
    p.add_argument(
        "--json",
        action="store_true",
        help='print one JSON document: {"beta", "residue_method", "n_equivalent", '
        '"loads": [{"signal", "damage", "n_cycles", "max_amplitude", '
        '"equivalent_amplitude"}]}; with --sn-curve each load also has "miner": '
        '{"elementary", "original", "haibach"} and with a target "life": {"target_km", '
        '"ride_km", "damage_at_target", "life_km", ...}',
    )
    return p


def _ride(columns: dict[str, Any], args: argparse.Namespace, source: str) -> dict[str, Any]:
    """The ride's length in km and h, as far as the file tells (None where it does not)."""
    from onboard.durability import ride_distance_m, ride_duration_s
    from onboard.errors import InputError

    ride: dict[str, Any] = {"ride_km": None, "ride_h": None, "distance_from": None}
    if "t_s" in columns:
        ride["ride_h"] = ride_duration_s(columns["t_s"]) / 3600.0
    if "t_s" in columns and "speed_mps" in columns:
        ride["ride_km"] = ride_distance_m(columns["t_s"], columns["speed_mps"]) / 1000.0
        ride["distance_from"] = "speed_mps"
    elif "s_m" in columns and np.isfinite(columns["s_m"]).all():
        ride["ride_km"] = float(columns["s_m"][-1] - columns["s_m"][0]) / 1000.0
        ride["distance_from"] = "s_m"
    if args.target_km is not None and not ride["ride_km"]:
        raise InputError(
            f"{source}: --target-km needs the ride's distance, from t_s and speed_mps or "
            "from s_m; the file has neither (use --target-h with t_s instead)")
    if args.target_h is not None and not ride["ride_h"]:
        raise InputError(f"{source}: --target-h needs a t_s column that increases")
    return ride


def _life(haibach: float, ride: dict[str, Any], args: argparse.Namespace) -> dict[str, Any]:
    """The "life" entry: the contract's keys first, hours alongside."""
    from onboard.durability import extrapolate_life

    km, h = ride["ride_km"], ride["ride_h"]
    if args.target_km is not None:
        life = extrapolate_life(haibach, km, args.target_km)
        target_km, target_h = args.target_km, (args.target_km * h / km if h else None)
    else:
        life = extrapolate_life(haibach, h, args.target_h)
        target_h, target_km = args.target_h, (args.target_h * km / h if km else None)
    per = haibach / km if km else None
    per_h = haibach / h if h else None
    return {
        "target_km": target_km,
        "ride_km": km,
        "damage_at_target": life.damage_at_target,
        "life_km": json_number(extrapolate_life(haibach, km, 1.0).life) if km else None,
        "target_h": target_h,
        "ride_h": h,
        "life_h": json_number(extrapolate_life(haibach, h, 1.0).life) if h else None,
        "rule": "haibach",
        "distance_from": ride["distance_from"],
        "damage_per_km": per,
        "damage_per_h": per_h,
    }


def _miner(x: np.ndarray, curve: Any, args: argparse.Namespace) -> Any:
    """Miner damage of one load (streamed, no cycles kept)."""
    from onboard.durability import MinerDamage, collect

    miner = collect(x, sn_curve=curve, residue=args.residue, hysteresis=args.hysteresis,
                    nan_policy=args.nan).miner
    return miner if miner is not None else MinerDamage(0.0, 0.0, 0.0, 0.0)


def run(args: argparse.Namespace) -> int:
    """Compute and print."""
    from pathlib import Path

    from onboard.durability import (
        EXAMPLE_PART,
        check_unit,
        damage,
        damage_equivalent_amplitude,
        load_part,
    )
    from onboard.errors import ConfigError, InputError
    from onboard.outfiles import check_output

    if args.spectrum:  # refused before any work, never onto the input
        check_output(args.spectrum, "--spectrum", [args.input])
    if (args.target_km is not None or args.target_h is not None) and not args.sn_curve:
        raise ConfigError("--target-km and --target-h need --sn-curve PART.toml (the part's "
                          "S-N curve gives the damage that is extrapolated)")
    for name in ("target_km", "target_h"):
        v = getattr(args, name)
        if v is not None and not (math.isfinite(v) and v > 0):
            raise ConfigError(f"--{name.replace('_', '-')} must be > 0, not {v:g}")
    if args.sn_curve == "example" and not Path(args.sn_curve).exists():
        args.sn_curve = str(EXAMPLE_PART)
    part = load_part(args.sn_curve) if args.sn_curve else None
    columns = read_columns(args.input, list(args.signal or []))
    names = list(args.signal or [c for c in columns if c.lower().endswith(_LOAD_SUFFIXES)])
    if not names:
        raise InputError(
            f"{args.input}: no load column found (names ending in _n, _nm, _kn, _knm); "
            f"name one with --signal, the header has {list(columns)}"
        )
    if part is not None:
        for name in names:
            check_unit(part.sn_curve, name, f"{args.sn_curve}: the S-N curve")
    ride = _ride(columns, args, args.input) if part is not None else None
    rows = []
    for name in names:
        with about_column(args.input, name):
            d = damage(columns[name], beta=args.beta, residue=args.residue,
                       hysteresis=args.hysteresis, nan_policy=args.nan)
        l_a = damage_equivalent_amplitude(d.damage, args.n_equivalent, d.beta)
        extra: dict[str, Any] = {}
        if part is not None:
            x = columns[name]
            if args.nan == "omit":
                x = x[np.isfinite(x)]
            if len(x) == 0:
                raise InputError(f"{args.input}: column {name} has no samples (all empty "
                                 "or NaN): it has no damage and no life")
            with about_column(args.input, name):
                miner = _miner(columns[name], part.sn_curve, args)
            extra["miner"] = {"elementary": miner.elementary, "original": miner.original,
                              "haibach": miner.haibach}
            if d.n_cycles == 0:
                print(f"motoprofile: note: {name} has no cycles (a constant signal?): no "
                      "damage, the life is infinite", file=sys.stderr)
            if ride is not None and (args.target_km is not None or args.target_h is not None):
                extra["life"] = _life(miner.haibach, ride, args)
        rows.append((name, d, l_a, extra))
    if args.spectrum:
        _write_spectrum(args, columns, names, rows)
    if args.json:
        doc: dict[str, Any] = {
            "beta": args.beta,
            "residue_method": args.residue,
            "n_equivalent": args.n_equivalent,
            "loads": [
                {
                    "signal": name,
                    "damage": d.damage,
                    "n_cycles": d.n_cycles,
                    "max_amplitude": d.max_amplitude,
                    "equivalent_amplitude": json_number(l_a),
                    **extra,
                }
                for name, d, l_a, extra in rows
            ],
        }
        if part is not None:
            sn = part.sn_curve
            doc["sn_curve"] = {
                "file": str(args.sn_curve), "part": part.name, "source": part.source,
                "unit": sn.unit, "amplitude_at_knee": sn.amplitude_at_knee,
                "cycles_at_knee": sn.cycles_at_knee, "slope": sn.slope,
                "slope_after_knee": sn.haibach_slope,
                "mean_stress_sensitivity": sn.mean_stress_sensitivity,
            }
        print_json(doc)
        return 0
    out = sys.stdout
    out.write(
        f"{args.input}: pseudo-damage with beta {args.beta:g}, residue {args.residue}; "
        f"L_a for N_a = {args.n_equivalent:g} cycles\n\n"
    )
    out.write(f"{'signal':<20} {'damage':>14} {'cycles':>12} {'max ampl.':>12} {'L_a':>12}\n")
    for name, d, l_a, _ in rows:
        out.write(
            f"{name:<20} {d.damage:14.6g} {d.n_cycles:12g} {d.max_amplitude:12.6g} {l_a:12.6g}\n"
        )
    if part is not None:
        _write_miner(out, args, part, rows)
    return 0


def _write_spectrum(args: argparse.Namespace, columns: dict[str, Any], names: list[str],
                    rows: list[Any]) -> None:
    """The load spectra of ``names`` as a PNG (with L_a) or a CSV, extrapolated to the target."""
    from pathlib import Path

    from onboard.durability import column_unit, load_spectrum, rainflow
    from onboard.errors import ConfigError, InputError
    from onboard.outfiles import atomic_output, atomic_write_bytes

    out = Path(args.spectrum)
    if out.suffix.lower() not in (".png", ".csv"):
        raise ConfigError(f"--spectrum {out}: give a .png (plot) or .csv file")
    scale = 1.0
    for _, _, _, extra in rows:
        life = extra.get("life")
        if life is not None:
            scale = (life["target_km"] / life["ride_km"] if args.target_km is not None
                     else life["target_h"] / life["ride_h"])
    spectra = {}
    for name in names:
        with about_column(args.input, name):
            cycles = rainflow(columns[name], hysteresis=args.hysteresis,
                              nan_policy=args.nan).cycles(args.residue)
        if len(cycles):
            spectra[name] = load_spectrum(cycles, scale)
    if out.suffix.lower() == ".csv":
        lines = ["signal,amplitude,cumulative_cycles"]
        for name, sp in spectra.items():
            lines += [f"{name},{a!r},{h!r}" for a, h in
                      zip(sp.amplitude.tolist(), sp.cumulative_cycles.tolist(), strict=True)]
        atomic_write_bytes(out, ("\n".join(lines) + "\n").encode("utf-8"))
        return
    from onboard.plots import plot_load_spectra

    if not spectra:
        raise InputError(f"{args.input}: no cycles in {names}: no load spectrum to draw")
    target = (f", extrapolated to {args.target_km:g} km" if args.target_km is not None else
              f", extrapolated to {args.target_h:g} h" if args.target_h is not None else "")
    with atomic_output(out) as tmp:
        plot_load_spectra(spectra, tmp, units={n: column_unit(n) for n in spectra},
                          beta=args.beta, n_equivalent=args.n_equivalent, title_suffix=target)


def _write_miner(out: Any, args: argparse.Namespace, part: Any, rows: list[Any]) -> None:
    sn = part.sn_curve
    unit = sn.unit or "load unit"
    out.write(
        f"\nMiner damage against {args.sn_curve}"
        f"{' (' + part.name + ')' if part.name else ''}: S_D {sn.amplitude_at_knee:g} {unit} "
        f"at N_D {sn.cycles_at_knee:g}, k {sn.slope:g}, k2 (Haibach) {sn.haibach_slope:g}, "
        f"M {sn.mean_stress_sensitivity:g}\n")
    out.write(f"{'signal':<20} {'elementary':>14} {'original':>14} {'haibach':>14}\n")
    for name, _, _, extra in rows:
        m = extra["miner"]
        out.write(f"{name:<20} {m['elementary']:14.6g} {m['original']:14.6g} "
                  f"{m['haibach']:14.6g}\n")
    if args.target_km is None and args.target_h is None:
        return
    unit_t = "km" if args.target_km is not None else "h"
    out.write(f"\nlife (Miner-Haibach), extrapolated to {args.target_km or args.target_h:g} "
              f"{unit_t}:\n")
    out.write(f"{'signal':<20} {'ride ' + unit_t:>12} {'D at target':>14} "
              f"{'life ' + unit_t:>14}\n")
    for name, _, _, extra in rows:
        life = extra["life"]
        ride = life["ride_km"] if unit_t == "km" else life["ride_h"]
        value = life["life_km"] if unit_t == "km" else life["life_h"]
        shown = "infinite" if value is None else f"{value:.6g}"
        out.write(f"{name:<20} {ride:12.6g} {life['damage_at_target']:14.6g} {shown:>14}\n")
