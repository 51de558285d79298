"""``motoprofile demo``: the whole mission on embedded defaults, no hardware, no server to install.

1. starts the fleet service on SQLite in a temporary data directory and creates tokens;
2. builds vertical, lateral and longitudinal damage-score matrices with the
   built-in model (cached) and uploads them;
3. simulates a fleet of customers drawn from personas: each is a motorcycle
   playing CAN frames of the demo DBC on a bus (python-can ``virtual`` by
   default) with an onboard unit attached that classifies live, records
   MCAP, spools the classified log and uploads it (on a bus that stamps
   frames on arrival, such as SocketCAN, in real time with the bike in a
   child process: :mod:`motoprofile.playback`);
4. ranks the customers by vertical, lateral and longitudinal matrices and
   names the design-relevant one of each kind at a percentile (and compares
   the personas: the sporty rider should rank above the commuter laterally
   and longitudinally);
5. rebuilds that customer's track and speed profiles, simulates the loads
   for the expert rider and shortens the track to its damage-equivalent
   segments;
6. writes an HTML report with plots and prints a summary.

Every step runs what a user's command runs, through the same library calls
(:mod:`motoprofile.demo.steps`, one function per command) and the same HTTP
API: the fleet is a real uvicorn process, uploads go over HTTP, replay asks
the fleet. This module is the ``demo`` command group of ``motoprofile``
(:func:`register`, found by :mod:`motoprofile.cli` like the other groups);
it parses, calls the steps in order and prints.

Imports the standard library and :mod:`motoprofile.playback`,
:mod:`motoprofile.demo.steps` here; numpy, httpx, :mod:`onboard` and
:mod:`replay` inside the functions that need them.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from motoprofile.demo import steps
from motoprofile.demo.steps import KIND_LOADS, LOADS
from motoprofile.playback import FAST_SPEED_FACTOR, playback_for, ride_customer

__all__ = ["add_parser", "register", "run"]

DESCRIPTION = """\
Run the motoprofile main job on embedded defaults. Nothing to install or
configure: a fleet service starts on SQLite in a temporary folder, a
population of customers (commuters, tourers, sporty and off-road riders;
one of each first when --customers allows, the rest drawn by the personas'
shares) ride synthetic roads of known ISO 8608 class, each bike's CAN frames
go over a python-can bus to an onboard unit that classifies them live and
uploads the classified log; the fleet ranks the customers by vertical,
lateral and longitudinal damage scores and names the design-relevant
customer of each kind (and says whether the sporty rider ranks above the
commuter); replay rebuilds the vertical design-relevant customer's roads as
OpenCRG, OpenDRIVE and speed profiles, simulates the loads and finds the
damage-equivalent short track. A report (HTML with plots) lands in --out.

On python-can's virtual bus the frames keep their time stamps, so the rides
play --speed-factor times faster than real time. SocketCAN (a real kernel,
e.g. vcan0) and udp_multicast (kept on this machine's loopback) stamp frames
on arrival, so there each bike is an 'onboard simulate' process playing in
real time (--speed-factor 1; other factors are refused), and the demo takes
as long as the rides do: size it with --customers and --hours.
Damage-matrix cells are cached in $MOTOPROFILE_CACHE or ~/.cache/motoprofile.
"""

EPILOG = """\
examples:
  motoprofile demo
  motoprofile demo --customers 3 --hours 0.03 --seeds 1 --out small-demo
  motoprofile demo --bus socketcan:vcan0 --customers 2 --hours 0.01 --seeds 1
  motoprofile demo --bus udp_multicast:239.74.163.2 --customers 2 --hours 0.01
"""

def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``demo`` command to a top-level parser (as the other groups register)."""
    add_parser(subparsers).set_defaults(_run=run)


def add_parser(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """The ``demo`` command's parser."""
    p = sub.add_parser("demo", help="run the whole mission on embedded defaults (start here)",
                       description=DESCRIPTION, epilog=EPILOG,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", default="demo-out", metavar="DIR",
                   help="folder for the report and every file made (default: %(default)s)")
    p.add_argument("--customers", type=int, default=8,
                   help="customers in the fleet (default: %(default)s)")
    p.add_argument("--hours", type=float, default=0.15,
                   help="riding per customer in hours (default: %(default)s = 9 min)")
    p.add_argument("--percentile", type=float, default=95.0,
                   help="design-relevant customer at this percentile (default: 95)")
    p.add_argument("--bus", default="virtual", metavar="INTERFACE[:CHANNEL]",
                   help="bus for the simulated motorcycles: virtual (default, one channel per "
                        "customer), socketcan:vcan0 where the kernel has CAN, or "
                        "udp_multicast:GROUP on the loopback (customers ride one after the "
                        "other, in real time)")
    p.add_argument("--speed-factor", type=float, metavar="F",
                   help="on the virtual bus: play the rides F times faster than real time "
                        f"(default: {FAST_SPEED_FACTOR:g}); other buses play in real time (1)")
    p.add_argument("--seeds", type=int, default=3,
                   help="road seeds per damage-matrix cell (default: 3)")
    p.add_argument("--executor", default="local:2", metavar="SPEC",
                   help="where damage-matrix cells are simulated: local:N, serial (no "
                        "process pool, e.g. where /dev/shm is missing) or dask://HOST:PORT "
                        "(default: %(default)s)")
    p.add_argument("--seed", type=int, default=1, help="population seed (default: 1)")
    p.add_argument("--personas", metavar="FILE", help="personas TOML (default: the shipped set)")
    p.add_argument("--fleet-data", metavar="DIR",
                   help="keep the fleet's database in DIR (default: a temporary folder that "
                        "is removed at the end)")
    return p


class _Step:
    def __init__(self, total: int) -> None:
        self.total, self.k, self.t0 = total, 0, time.perf_counter()

    def __call__(self, text: str) -> None:
        self.k += 1
        print(f"[{self.k}/{self.total}] {text}  ({time.perf_counter() - self.t0:.0f} s)",
              flush=True)


def _check_summary(check: list) -> str:
    """One line per load of the Table 4.9 check (replay.loads.validation.MatrixCheck)."""
    lines = ["      Table 4.9 check, the simulated ride classified back: matrix estimate / "
             "damage of its loads (median matrix, min .. max matrices; thesis: F_z front "
             "1.86, rear 2.70)"]
    nan = float("nan")
    for c in check:
        q = c.quotient
        lines.append(f"      {c.load:>11}: {q.get('median', nan):.2f} ({q.get('min', nan):.2f} "
                     f".. {q.get('max', nan):.2f}), {100 * c.uncovered_share:.0f} % of its "
                     "classified seconds uncovered")
    return "\n".join(lines)


def _equivalent_summary(equivalent: dict) -> str:
    """The demo's last lines on the damage-equivalent track: the road really written
    and the share of each load's damage that riding it reproduces."""
    w, ver = equivalent["written"], equivalent.get("verified") or {}
    lines = [f"\ndamage-equivalent track: {equivalent['segments']} segments of 15 m in "
             f"{w['pieces']} pieces, written as a {w['length_m']:.0f} m road "
             f"({100 * w['length_share']:.0f} % of the original {w['original_length_m']:.0f} m)"]
    if ver:
        how = equivalent["verification"]
        shares = ", ".join(f"{load} {100 * v['share']:.0f} %" for load, v in ver.items()
                           if v["share"] is not None)
        verdict = ("kept for every load" if how["kept"] else
                   f"NOT kept for {', '.join(how['not_kept'])}")
        rounds = (equivalent.get("repair") or {}).get("rounds", 0)
        lines.append(f"verified on the written road (share of the original damage, promise "
                     f"p = 0.9): {shares}; {verdict}"
                     + (f" after {rounds} repair round(s)" if rounds else ""))
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    import httpx
    import numpy as np

    from motoprofile.personas import draw_legs, load_personas
    from motoprofile.report import persona_comparison, write_report
    from onboard.can.bus import af_can_available
    from onboard.errors import ConfigError
    from replay.loads.validation import check_ride

    if args.customers < 1 or args.hours <= 0 or not 0 < args.percentile <= 100:
        raise ConfigError("--customers >= 1, --hours > 0 and 0 < --percentile <= 100, please")
    playback = playback_for(args.bus, args.speed_factor)
    if playback.interface == "socketcan" and not (af_can := af_can_available())[0]:
        raise ConfigError(f"--bus {args.bus}: {af_can[1]}; use --bus virtual, or run the demo "
                          "where the kernel has CAN (e.g. inside vcan-vm)")
    if playback.note:
        print(f"motoprofile demo: {playback.note} (--speed-factor 1): the rides take "
              f"{args.customers} x {args.hours * 60:.1f} min or more", flush=True)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    step = _Step(6)
    t_start = time.perf_counter()
    personas = load_personas(args.personas)
    rng = np.random.default_rng(args.seed)
    shares = np.array([p.share for p in personas])
    with tempfile.TemporaryDirectory(prefix="motoprofile-demo-") as tmp, \
            steps.fleet_service(Path(args.fleet_data or tmp), out / "fleet.log") as (url, db), \
            steps.Tokens(db) as tokens:
        step(f"fleet service on {url} (SQLite in {tmp}); creating tokens")
        admin, analyst = tokens.create("admin"), tokens.create("analyst")

        step("damage-score matrices with the built-in model, vertical, lateral and "
             "longitudinal (cached after the first run)")
        for kind in KIND_LOADS:
            steps.damage_matrices(out / "matrices", kind, args.seeds, args.executor)
        steps.upload_matrices(url, admin, out / "matrices", LOADS)

        where = (f"one after the other on {playback.bus(0)}" if playback.channel else
                 f"each bike on its own '{playback.interface}' bus")
        speed = (f"{playback.speed_factor:g}x real time" if playback.speed_factor != 1 else
                 "in real time")
        step(f"{args.customers} customers ride ({where}, {speed}) with an onboard unit that "
             "classifies live, records MCAP and uploads")
        customers = []
        for k in range(args.customers):
            # one customer of each persona first (so every kind's ranking can be checked
            # on all personas), the rest drawn by the personas' shares
            persona = (personas[k] if args.customers >= len(personas) > k else
                       personas[int(rng.choice(len(personas), p=shares / shares.sum()))])
            vehicle_id = f"demo-{k + 1:03d}-{persona.name}"
            legs = draw_legs(persona, rng, args.hours * 3600.0)
            info = ride_customer(vehicle_id, legs, 1000 * args.seed + k, playback,
                                 playback.bus(k), out / "customers", 1.7e9 + 86400.0 * k)
            status = steps.upload_spool(url, tokens.create("vehicle", vehicle_id),
                                        info["spool"])
            if status:
                return status
            customers.append({"vehicle_id": vehicle_id, "persona": persona.name, **info})
            print(f"      {vehicle_id}: {info['km']:.1f} km in {info['duration_s']:.0f} s, "
                  f"{info['frames']:,} of {info['sent']:,} frames ({info['dropped']} dropped), "
                  f"{100 * info['accuracy']:.1f} % of seconds classified as the true road",
                  flush=True)

        step(f"ranking at the {args.percentile:g}th percentile")
        rankings = {}
        for load in LOADS:
            r = httpx.get(f"{url}/v1/ranking", params={"load": load,
                                                       "percentile": args.percentile},
                          headers={"Authorization": f"Bearer {analyst}"}, timeout=30)
            r.raise_for_status()
            rankings[load] = r.json()
        design = rankings["fz_front_n"]["design_relevant"]["vehicle_id"]
        persona_of = {c["vehicle_id"]: c["persona"] for c in customers}
        for kind, loads in KIND_LOADS.items():
            for load in loads:
                dr = rankings[load]["design_relevant"]
                print(f"      {kind:>12} {load:>11}: design-relevant {dr['vehicle_id']} "
                      f"({persona_of.get(dr['vehicle_id'], '?')}), "
                      f"score {dr['damage_score']:.3g}")
        for line in persona_comparison(rankings, persona_of):
            print(f"      {line}")

        step(f"replay: {design}'s track, speed profiles, loads, damage-equivalent track")
        track_dir = out / "track"
        seed_dir = steps.customer_track(url, analyst, design, track_dir)
        loads_csv = out / "loads-expert.csv"
        steps.track_loads(seed_dir / "road.crg", seed_dir / "speed-expert.csv", loads_csv,
                          fs_hz=200.0)
        # Thesis Table 4.9: the simulated ride classified back, its damage against the
        # matrices' estimate from its own class x speed histogram.
        steps.classify_loads(loads_csv, out / "loads-expert.json")
        check = check_ride(loads_csv, out / "loads-expert.json", out / "matrices")
        print(_check_summary(check), flush=True)
        equivalent = steps.equivalent_track(loads_csv, seed_dir / "road.crg",
                                            out / "equivalent.crg", out / "equivalent.json")
        profile = httpx.get(f"{url}/v1/customers/{design}/profile",
                            headers={"Authorization": f"Bearer {analyst}"}, timeout=60).json()
        detail = httpx.get(f"{url}/v1/customers/{design}",
                           headers={"Authorization": f"Bearer {analyst}"}, timeout=60).json()

        step("report")
        report = write_report(out, customers=customers, rankings=rankings, design=design,
                              profile=profile, equivalent=equivalent, track_dir=track_dir,
                              seed_dir=seed_dir, loads_csv=loads_csv, check=check,
                              wall_s=time.perf_counter() - t_start,
                              percentile=args.percentile,
                              longitudinal=detail["histograms"].get("longitudinal"))
    leaders = [loads[0] for loads in KIND_LOADS.values()]
    print(f"\n{'customer':<28} {'persona':<9} {'km':>6}"
          + "".join(f" {load + ' score':>17} {'rank':>4}" for load in leaders))
    tables = {load: {c["vehicle_id"]: c for c in rankings[load]["customers"]}
              for load in leaders}
    for c in sorted(customers, key=lambda c: tables["fz_front_n"].get(c["vehicle_id"], {})
                    .get("rank", 99)):
        marks = [kind for kind, loads in KIND_LOADS.items()
                 if rankings[loads[0]]["design_relevant"]["vehicle_id"] == c["vehicle_id"]]
        mark = f"  <- design-relevant ({', '.join(marks)})" if marks else ""
        cols = ""
        for load in leaders:
            row = tables[load].get(c["vehicle_id"], {})
            cols += f" {row.get('damage_score', float('nan')):>17.4g} {row.get('rank', '-'):>4}"
        print(f"{c['vehicle_id']:<28} {c['persona']:<9} {c['km']:>6.1f}{cols}{mark}")
    print(_equivalent_summary(equivalent))
    print(f"done in {time.perf_counter() - t_start:.0f} s; report: {report}")
    return 0
