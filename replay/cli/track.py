"""``motoprofile replay track``: virtual tracks of a customer (thesis Sections 4.2.3-4.3.3)."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path
from typing import Any

__all__ = ["add_parser", "run"]

def add_parser(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """The ``track`` sub-command."""
    p = sub.add_parser(
        "track",
        help="write OpenCRG roads, OpenDRIVE plan views and speed profiles of a customer",
        description=(
            "Rebuild a customer's roads as virtual tracks: per road seed an OpenCRG road "
            "(ISO 8608 profile by sine superposition, thesis Eq. 4.4-4.8, with the correct "
            "one-sided amplitude), an OpenDRIVE plan view (clothoid trapezoid curves, Eq. "
            "4.9-4.11) and a 10 Hz speed profile per rider (Section 4.2.4), plus plots and "
            "summary.json. Writes DIR/seed-<k>/road.crg, road.xodr, speed-<rider>.csv and "
            "DIR/summary.json; nothing is left behind if it fails."),
        epilog="Example: motoprofile replay track --profile customer.json --rider expert "
               "--seeds 9 -o out/",
    )
    src = p.add_argument_group("where the customer profile comes from (one of)")
    src.add_argument("--profile", metavar="FILE",
                     help="a motoprofile.customer-profile/1 JSON file")
    src.add_argument("--fleet", metavar="URL",
                     help="the fleet service, e.g. http://127.0.0.1:8000 (with --customer "
                          "or --design-relevant)")
    src.add_argument("--customer", metavar="ID", help="vehicle_id of the customer (with --fleet)")
    src.add_argument("--design-relevant", metavar="LOAD@P",
                     help="ask the fleet service for the design-relevant customer of LOAD at "
                          "percentile P, e.g. fz_front_n@95")
    src.add_argument("--token-file", metavar="FILE",
                     help="bearer token for the fleet service (default: $MOTOPROFILE_TOKEN)")
    src.add_argument("--insecure-http", action="store_true",
                     help="send the token over plain http to another machine (by default "
                          "only https, or http to this machine)")
    p.add_argument("--rider", action="append", metavar="NAME|FILE",
                   help="rider type: beginner, advanced, expert (thesis Table 4.5) or a rider "
                        "TOML file; repeat for several (default: all three)")
    p.add_argument("--seeds", type=int, default=3, metavar="N",
                   help="number of road seeds (default 3, as the thesis' three rounds)")
    p.add_argument("--first-seed", type=int, default=0, metavar="S",
                   help="seeds are S .. S+N-1 (default 0); directories are seed-<seed>")
    p.add_argument("-o", "--out", required=True, metavar="DIR", help="output directory")
    p.add_argument("--force", action="store_true",
                   help="replace DIR if it exists and is not empty")
    road = p.add_argument_group("road profile")
    road.add_argument("--method", choices=("sines", "fft"), default="sines",
                      help="sines: the thesis' equally spaced sines (default); fft: one line "
                           "per FFT bin of the whole road (no 1/dn repetition)")
    road.add_argument("--sines", type=int, default=1000, metavar="N",
                      help="number of sines (default 1000, thesis Eq. 4.7)")
    road.add_argument("--band", default="0.011:2.83", metavar="LO:HI",
                      help="band of the road PSD in cycles/m (default 0.011:2.83, thesis Eq. "
                           "4.3)")
    road.add_argument("--amplitude", choices=("one-sided", "thesis"), default="one-sided",
                      help="one-sided: A = sqrt(2 G_d dn) (correct, default); thesis: Eq. 4.5, "
                           "half the PSD")
    road.add_argument("--blend-m", type=float, default=5.0,
                      help="length over which the amplitude moves between classes (m)")
    road.add_argument("--ds-m", type=float, default=0.05, help="road grid spacing (m)")
    road.add_argument("--width-m", type=float, default=3.0, help="road width (m)")
    road.add_argument("--lateral-lines", type=int, default=2,
                      help="long sections across the CRG (same profile on each; default 2)")
    trk = p.add_argument_group("trajectory and speed")
    trk.add_argument("--min-curve-m", type=float, default=2.0,
                     help="curves shorter than this are dropped and reported (m)")
    trk.add_argument("--max-curvature", type=float, default=0.5,
                     help="sharper curvatures are limited to this and reported (1/m)")
    trk.add_argument("--speed-ds-m", type=float, default=1.0,
                     help="distance grid of the speed profile (m)")
    trk.add_argument("--fs-hz", type=float, default=10.0, help="rate of the speed CSV (Hz)")
    p.add_argument("--no-plots", action="store_true", help="write no PNG plots")
    p.add_argument("--jobs", type=int, default=0, metavar="N",
                   help="worker processes for the road seeds (default: one per core)")
    bar = p.add_mutually_exclusive_group()
    bar.add_argument("--progress", dest="progress", action="store_true", default=None,
                     help="draw the progress bar even if stderr is not a terminal")
    bar.add_argument("--no-progress", dest="progress", action="store_false")
    p.add_argument("--json", action="store_true",
                   help="print summary.json on stdout and nothing else there")
    return p


def _band(text: str) -> tuple[float, float]:
    from replay.errors import ReplayError

    lo, _sep, hi = text.partition(":")
    try:
        return float(lo), float(hi)
    except ValueError:
        raise ReplayError(f"--band {text!r} must be LO:HI in cycles/m, e.g. 0.011:2.83") from None


def _profile(args: argparse.Namespace) -> tuple[Any, dict[str, Any]]:
    from onboard.customer_profile import read_customer_profile
    from replay.errors import ReplayError
    from replay.fleet_client import (
        design_relevant_customer,
        fetch_profile,
        parse_load_at,
        read_token,
    )

    if args.profile and (args.fleet or args.customer or args.design_relevant):
        raise ReplayError("give either --profile or --fleet (with --customer or "
                          "--design-relevant), not both")
    if args.profile:
        return read_customer_profile(args.profile), {"kind": "file", "profile": args.profile}
    if not args.fleet:
        raise ReplayError("say where the customer profile comes from: --profile FILE, or "
                          "--fleet URL with --customer ID or --design-relevant LOAD@P")
    if bool(args.customer) == bool(args.design_relevant):
        raise ReplayError("with --fleet give exactly one of --customer ID and "
                          "--design-relevant LOAD@P")
    token = read_token(args.token_file)
    source: dict[str, Any] = {"kind": "fleet", "url": args.fleet}
    vehicle = args.customer
    if args.design_relevant:
        load, pct = parse_load_at(args.design_relevant)
        vehicle = design_relevant_customer(args.fleet, load, pct, token,
                                           insecure_http=args.insecure_http)
        source.update(load=load, percentile=pct)
    source["vehicle_id"] = vehicle
    return fetch_profile(args.fleet, vehicle, token, insecure_http=args.insecure_http), source


def run(args: argparse.Namespace) -> int:
    """Build the track and write every file."""
    from onboard.outfiles import print_json
    from replay.errors import ReplayError
    from replay.progress import ProgressBar
    from replay.riders import resolve_rider
    from replay.road import RoadSettings
    from replay.run import DEFAULT_RIDERS, TrackOptions, check_output_dir, track_report, write_track
    from replay.track import track_from_profile

    out = Path(args.out)
    check_output_dir(out, args.force)  # before any download or computation
    if args.seeds < 1:
        raise ReplayError(f"--seeds must be at least 1, got {args.seeds}")
    riders = [resolve_rider(r) for r in (args.rider or DEFAULT_RIDERS)]
    lo, hi = _band(args.band)
    options = TrackOptions(
        road=RoadSettings(method=args.method, n_min_cpm=lo, n_max_cpm=hi, sines=args.sines,
                          amplitude=args.amplitude, blend_m=args.blend_m, ds_m=args.ds_m),
        width_m=args.width_m, lateral_lines=args.lateral_lines, speed_ds_m=args.speed_ds_m,
        fs_hz=args.fs_hz, plots=not args.no_plots,
        jobs=args.jobs if args.jobs > 0 else min(os.cpu_count() or 1, args.seeds))
    if options.plots:
        from replay.plots import require_matplotlib

        require_matplotlib()
    profile, source = _profile(args)
    track = track_from_profile(profile, min_curve_m=args.min_curve_m,
                               max_curvature_1pm=args.max_curvature)
    for text in track.warnings:
        print(f"motoprofile: warning: {text}", file=sys.stderr)
    seeds = list(range(args.first_seed, args.first_seed + args.seeds))
    summary = write_track(track, riders, seeds, out, options, force=args.force, source=source,
                          progress=ProgressBar(enabled=args.progress))
    if args.json:
        print_json(summary)
        return 0
    for line in track_report(track, riders, summary, out):
        print(line)
    return 0
