"""``motoprofile replay equivalent``: the shortest track that keeps p of every load's damage."""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

DESCRIPTION = """\
Shorten a set of tracks to their damage-equivalent segments (thesis
Section 3.2.3): the fewest segments whose pseudo-damage reaches a share p of
every load's total, and among those the one with the most damage in total
(d_comp, Eq. 3.13). Solved exactly as a mixed-integer program (HiGHS); the
thesis' enumeration gives the same answer but only for a handful of segments.

Either give the damage table yourself, --damage D.csv with one row per
segment:
    track,segment,length_m,<load>,<load>,...
(the pseudo-damage of each load on that segment, e.g. from an MBS tool; any
unit per load, each is compared with its own total), or give simulated
tracks, --track LOADS.csv[@ROAD.crg] (repeatable; LOADS.csv from
'motoprofile replay simulate', with s_m and load columns) with --segment-m:
the tracks are cut into segments of that length and each segment's
pseudo-damage is counted (Eq. 3.4-3.6).

-o SHORT.crg writes the selection as one OpenCRG road to ride from start to
end: neighbouring selected segments stay one piece; between pieces a join
keeps the road that followed the first piece for one wheelbase, then fades
over --join-m into the road that came before the next piece (height and
slope continuous: no steps), long enough to change speed at
--join-accel-mps2; one flat run-in and one run-out of --run-m for the whole
road (thesis Fig. 3.12 puts flat pieces around each segment only to
simulate it alone). Written length = selected + joins + run-in + run-out.
With -o the selection minimises that written length (--objective written:
every piece after the first counts one join of a wheelbase plus --join-m),
so it prefers fewer, longer pieces; --objective segments keeps the thesis'
rule (fewest segments, then most damage), the default without -o.

Then the written road is verified (--no-verify skips it): the built-in load
model (--vehicle) rides it at the segments' speeds (speed_mps of LOADS.csv;
constant acceleration over the joins) at LOADS.csv's sample rate, and each
load's pseudo-damage over the whole short ride is divided by that of the
original rides: the share of the original damage the short track really
reproduces, with what the joins add. The selection promised share >= p for
every load; the promise is kept when the verified share is at least
p - --tolerance. Segment damages miss cycles longer than a segment (pitch
under braking, say), so a load can fall short on the written road: then the
selection is made again with that load's p raised by its shortfall, written
and verified again, up to --repair rounds (0: report the shortfall only), and
the output says which p it took and whether the promise holds.
"""

EPILOG = """\
examples:
  motoprofile replay equivalent --damage segments.csv --p 0.9
  motoprofile replay equivalent --damage segments.csv --p 0.9 --p fz_front_n=0.95 --json
  motoprofile replay equivalent --track seed-1/loads.csv@seed-1/road.crg --segment-m 15 \\
      --p 0.9 -o short.crg
  motoprofile replay equivalent --track seed-1/loads.csv@seed-1/road.crg --segment-m 15 \\
      --p 0.9 -o short.crg --json | jq '.written_length_m, .verified'
"""


def add_parser(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    p = sub.add_parser("equivalent", help="damage-equivalent segments of tracks (Chapter 3)",
                       description=DESCRIPTION, epilog=EPILOG,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--damage", metavar="D.csv",
                     help="damage table: track,segment,length_m,<load>...")
    src.add_argument("--track", action="append", metavar="LOADS.csv[@ROAD.crg]",
                     help="a simulated track (repeatable); needs --segment-m")
    p.add_argument("--segment-m", type=float, metavar="L",
                   help="segment length in m for --track (the thesis used 15)")
    p.add_argument("--beta", type=float, default=5.0,
                   help="damage exponent for --track (default: 5)")
    p.add_argument("--p", action="append", required=True, metavar="P|LOAD=P",
                   help="share of the total damage to keep, in (0, 1]; a bare number sets "
                        "every load, LOAD=P one load (repeatable; Eq. 3.11)")
    p.add_argument("--time-limit-s", type=float, default=60.0,
                   help="solver time limit; past it the best selection is reported with "
                        "its optimality gap (default: %(default)s s)")
    out = p.add_argument_group("the short track (-o)")
    out.add_argument("-o", "--output", metavar="SHORT.crg",
                     help="write the selection as one OpenCRG road (needs --track with "
                          "@ROAD.crg for every selected track)")
    out.add_argument("--run-m", type=float, default=10.0,
                     help="flat run-in before the first piece and run-out after the last, m "
                          "(default: %(default)s)")
    out.add_argument("--join-m", type=float, default=5.0,
                     help="fade of a join from one road into the next, m; a join is one "
                          "wheelbase plus this, or longer to change speed "
                          "(default: %(default)s)")
    out.add_argument("--join-accel-mps2", type=float, metavar="A",
                     help="hardest acceleration or braking over a join, m/s^2 (default: half "
                          "the hardest of the original rides)")
    out.add_argument("--verify", action=argparse.BooleanOptionalAction, default=None,
                     help="ride the written road with the built-in load model and report "
                          "the damage it really reproduces (default: on with -o)")
    out.add_argument("--tolerance", type=float, default=0.05,
                     help="the promise share >= p counts as kept down to p minus this "
                          "(default: %(default)s)")
    out.add_argument("--repair", type=int, default=2, metavar="N",
                     help="when the verified share of a load falls short of p, select again "
                          "with its p raised by the shortfall, up to N times (default: "
                          "%(default)s; 0 reports the shortfall only)")
    out.add_argument("--vehicle", metavar="FILE",
                     help="vehicle TOML for the verification ride (default: the shipped "
                          "bike; give the one LOADS.csv was simulated with)")
    out.add_argument("--objective", choices=("written", "segments"),
                     help="what the selection minimises: the written road's length, joins "
                          "included (default with -o), or the number of segments, the "
                          "thesis' rule (default without -o)")
    p.add_argument("--json", action="store_true", help="print one JSON document on stdout")
    return p


def _shares(specs: list[str], loads: tuple[str, ...]) -> list[float]:
    from replay.equivalent import EquivalentTrackError

    share: dict[str, float] = {}
    default: float | None = None
    for spec in specs:
        name, sep, value = spec.rpartition("=")
        try:
            x = float(value)
        except ValueError:
            raise EquivalentTrackError(f"--p {spec!r}: expected a number or LOAD=number") from None
        if not sep:
            default = x
        elif name not in loads:
            raise EquivalentTrackError(
                f"--p {spec!r}: no load {name!r}; the table has {list(loads)}")
        else:
            share[name] = x
    missing = [n for n in loads if n not in share and default is None]
    if missing:
        raise EquivalentTrackError(f"--p gives no share for {missing}; add --p P for all loads")
    return [share.get(n, default) for n in loads]  # type: ignore[misc]


def _options(args: argparse.Namespace) -> Any:
    from replay.equivalent_run import EquivalentOptions

    return EquivalentOptions(
        segment_m=args.segment_m, beta=args.beta, time_limit_s=args.time_limit_s,
        output=args.output, run_m=args.run_m, join_m=args.join_m,
        join_accel_mps2=args.join_accel_mps2, verify=args.verify, tolerance=args.tolerance,
        repair=args.repair, vehicle=args.vehicle, objective=args.objective)


def run(args: argparse.Namespace) -> int:
    from replay.equivalent import read_damage_table
    from replay.equivalent_run import check_options, check_speeds, read_tracks, solve_equivalent

    opts = _options(args)
    check_options(opts, damage_table=bool(args.damage))
    rides: dict[str, Any] = {}
    roads: dict[str, str] = {}
    files: dict[str, str] = {}
    if args.damage:
        table = read_damage_table(args.damage)
    else:
        table, rides, roads, files = read_tracks(args.track, args.segment_m, args.beta)
        check_speeds(opts, rides, files)
    promise = dict(zip(table.loads, _shares(args.p, table.loads), strict=True))
    objective = args.objective or ("written" if args.output else "segments")
    sel, doc = solve_equivalent(table, promise, opts, rides=rides, roads=roads, files=files)
    if args.json:
        json.dump(doc, sys.stdout, indent=2, allow_nan=False)
        sys.stdout.write("\n")
        return 0
    total = doc["total_length_m"]
    print(f"{sel.segments} of {len(table.keys)} segments in {doc['objective']['pieces']} "
          f"piece(s), {doc['length_m']:.0f} m of "
          f"{total:.0f} m ({100 * doc['length_share']:.1f} % of the length; minimised: "
          f"{'the written length' if objective == 'written' else 'the segments'}); "
          f"{'proven optimal' if sel.optimal else f'NOT proven optimal (gap {sel.gap:.2g})'} "
          f"in {sel.solve_s:.2f} s")
    print(f"{'load':>20} {'p':>6} {'kept':>8}")
    for n in table.loads:
        p_n = doc.get("repair", {}).get("p_selected", doc["p"])[n]
        print(f"{n:>20} {p_n:>6.3f} {100 * doc['loads'][n]['share']:>7.2f}%")
    print("selected: " + ", ".join(f"{k['track']}/{k['segment']}" for k in doc["selected"]))
    if args.output:
        _print_short(doc)
    return 0


def _print_short(doc: dict[str, Any]) -> None:
    w = doc["written"]
    share = w["length_share"]
    print(f"short track: {w['pieces']} pieces ({w['segments']} segments, "
          f"{w['selected_m']:.0f} m) + {w['joins']} joins ({w['joins_m']:.0f} m) + run-in "
          f"{w['run_in_m']:.0f} m + run-out {w['run_out_m']:.0f} m = "
          f"{w['length_m']:.0f} m of road"
          + (f" ({100 * share:.0f} % of the original {w['original_length_m']:.0f} m)"
             if share is not None else "") + f" -> {w['path']}")
    ver, how = doc["verified"], doc["verification"]
    if ver is None:
        print("not verified (--no-verify): the share of the damage it really reproduces is "
              "unknown")
        return
    print(f"verified: the built-in load model (vehicle {how['vehicle']}) rode it at the "
          f"segments' speeds ({how['duration_s']:.0f} s at {how['fs_hz']:g} Hz); share of the "
          "original damage:")
    print(f"{'load':>20} {'p':>6} {'selected':>9} {'verified':>9} {'joins add':>10}")
    for load, v in ver.items():
        sel = doc["loads"][load]["share"]
        if v["share"] is None:
            print(f"{load:>20} {v['p']:>6.3f} {'-':>9} {'-':>9} {'-':>10}  no damage to keep "
                  "(the original rides vary by less than 1 mN)")
            continue
        mark = "" if v["kept"] else f"  NOT KEPT (below p - {how['tolerance']:g})"
        print(f"{load:>20} {v['p']:>6.3f} {100 * sel:>8.1f}% {100 * v['share']:>8.1f}% "
              f"{100 * v['joins_share']:>9.1f}%{mark}")
    repair = doc.get("repair") or {}
    if repair.get("rounds"):
        raised = {n: x for n, x in repair["p_selected"].items() if x != doc["p"][n]}
        print(f"selected again {repair['rounds']} time(s) with p raised for the short loads: "
              + ", ".join(f"{n} {doc['p'][n]:g} -> {x:.3f}" for n, x in raised.items()))
    if how["kept"]:
        print(f"the promise share >= p holds on the written road for every load (within "
              f"{how['tolerance']:g})")
    else:
        tried = (f"after {repair['rounds']} repair round(s) " if repair.get("rounds") else "")
        print(f"the promise share >= p is NOT kept on the written road {tried}for "
              f"{', '.join(how['not_kept'])}: allow more --repair rounds, raise --p for "
              "them, or take longer segments "
              "(--segment-m) so fewer cycles span two of them; if LOADS.csv was simulated "
              "with another vehicle, give it with --vehicle")
