"""The demo's report: one self-contained HTML page (plots embedded as PNG).

:func:`durability_section` is the part about the design-relevant customer's
simulated loads that a test engineer reads: load spectra with their
damage-equivalent constant amplitudes, the rainflow matrix and the level
crossings, and the life of an example part at a target distance.

Imports matplotlib (the ``plot`` extra), :mod:`onboard` and the standard library.
"""

from __future__ import annotations

import base64
import html
import json
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["check_section", "durability_section", "equivalent_section", "write_report"]

#: The wheel loads of the durability plots, in the order they are drawn.
WHEEL_LOADS = ("fz_front_n", "fx_front_n", "fz_rear_n", "fx_rear_n")
#: Target distance of the report's life table (a motorcycle's design life), km.
TARGET_KM = 50_000.0
#: N_a of the damage-equivalent amplitudes (thesis Eq. 3.3), as `onboard damage` uses it.
N_EQUIVALENT = 1e6

PERSONA_COLOURS = {"commuter": "#4575b4", "tourer": "#91bfdb", "sporty": "#d73027",
                   "offroad": "#8c510a"}


def _img(path: Path) -> str:
    if not path.exists():
        return f"<p><em>({html.escape(path.name)} was not made)</em></p>"
    data = base64.b64encode(path.read_bytes()).decode()
    return f'<img alt="{html.escape(path.stem)}" src="data:image/png;base64,{data}">'


def _ranking_plot(path: Path, rankings: dict[str, Any], persona_of: dict[str, str],
                  design: dict[str, str]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(rankings), figsize=(4.0 * len(rankings), 3.6),
                             layout="constrained")
    for ax, (load, r) in zip(np.atleast_1d(axes), rankings.items(), strict=True):
        rows = sorted(r["customers"], key=lambda c: c["rank"])
        names = [c["vehicle_id"] for c in rows]
        scores = [c["damage_score"] for c in rows]
        colours = [PERSONA_COLOURS.get(persona_of.get(n, ""), "0.6") for n in names]
        bars = ax.bar(range(len(rows)), scores, color=colours)
        for b, n in zip(bars, names, strict=True):
            if n == design[load]:
                b.set_edgecolor("black")
                b.set_linewidth(2.5)
        ax.set_yscale("log")
        ax.set_xticks(range(len(rows)), [str(c["rank"]) for c in rows])
        ax.set_xlabel("rank (1 = most damaging)")
        ax.set_title(f"{load}\ndesign-relevant: {design[load]}", fontsize=9)
    handles = [matplotlib.patches.Patch(color=c, label=p) for p, c in PERSONA_COLOURS.items()]
    fig.legend(handles=handles, loc="outside lower center", ncol=4)
    fig.savefig(path, dpi=100)
    plt.close(fig)


def _histogram_plot(path: Path, profile: dict[str, Any],
                    longitudinal: dict[str, Any] | None = None) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    hists = dict(profile["histograms"])
    if longitudinal is not None:
        hists["longitudinal"] = longitudinal
    kinds = [k for k in ("vertical", "lateral", "longitudinal") if k in hists]
    fig, axes = plt.subplots(1, len(kinds), figsize=(5.5 * len(kinds), 4), layout="constrained")
    for ax, kind in zip(np.atleast_1d(axes), kinds, strict=True):
        h = hists[kind]
        counts = np.array(h["counts"], dtype=float)
        im = ax.imshow(np.where(counts > 0, counts, np.nan), aspect="auto", cmap="viridis",
                       origin="upper" if kind == "lateral" else "lower")
        ax.set_xticks(range(len(h["speed_bins_mps"])), [f"{v:g}" for v in h["speed_bins_mps"]],
                      fontsize=7)
        labels = {"vertical": lambda r: r, "lateral": lambda r: f"{r:.4f}",
                  "longitudinal": lambda r: f"{r / 9.81:+.1f} g"}[kind]
        ax.set_yticks(range(len(h["rows"])), [labels(r) for r in h["rows"]], fontsize=7)
        ax.set_xlabel("speed bin (m/s)")
        ax.set_ylabel({"vertical": "ISO 8608 class", "lateral": "curvature (1/m)",
                       "longitudinal": "longitudinal acceleration"}[kind])
        ax.set_title(f"{kind}: seconds per cell (total {int(counts.sum())} s)")
        fig.colorbar(im, ax=ax, label="s")
    fig.savefig(path, dpi=100)
    plt.close(fig)


def _equivalent_plot(path: Path, loads_csv: Path, equivalent: dict[str, Any],
                     segment_m: float = 15.0) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from onboard.csvio import read_csv_columns

    cols = read_csv_columns(loads_csv)
    s, fz = cols["s_m"], cols["fz_front_n"]
    fig, ax = plt.subplots(figsize=(12, 3.2), layout="constrained")
    ax.plot(s, fz, lw=0.4, color="0.3")
    for k in equivalent["selected"]:
        lo = float(k["segment"]) * segment_m + s[0]
        ax.axvspan(lo, lo + segment_m, color="#d73027", alpha=0.25, lw=0)
    ax.set_xlabel("distance along the track (m)")
    ax.set_ylabel("front tyre load F_z (N)")
    ax.set_title(f"damage-equivalent segments (shaded): {equivalent['segments']} of 15 m keep "
                 f">= 90 % of every load's damage, {100 * equivalent['length_share']:.0f} % "
                 "of the length")
    fig.savefig(path, dpi=100)
    plt.close(fig)


def _spectra_plot(path: Path, cols: dict[str, np.ndarray], loads: list[str], scale: float,
                  target_km: float) -> dict[str, float]:
    """Load spectra extrapolated by ``scale``, each with L_a; returns L_a per load."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from onboard.durability import column_unit, load_spectrum, rainflow
    from onboard.plots import draw_load_spectrum

    n_cols = min(2, len(loads))
    n_rows = -(-len(loads) // n_cols)
    fig, axes = plt.subplots(n_rows, n_cols, figsize=(6.0 * n_cols, 3.8 * n_rows),
                             layout="constrained", squeeze=False)
    for ax in axes.flat[len(loads):]:
        ax.set_visible(False)
    l_a = {}
    for ax, load in zip(axes.flat, loads, strict=False):
        spectrum = load_spectrum(rainflow(cols[load]).cycles("repeated")).extrapolated(scale)
        l_a[load] = draw_load_spectrum(ax, spectrum, load, column_unit(load), beta=5.0,
                                       n_equivalent=N_EQUIVALENT)
        ax.set_title(f"{load} at {target_km:,.0f} km", fontsize=10)
        ax.legend(fontsize=8, loc="lower left")
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return l_a


def _matrix_crossings_plot(path: Path, x: np.ndarray, load: str, scale: float) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from onboard.durability import collect, column_unit, level_crossings, signal_edges
    from onboard.plots import draw_level_crossings, draw_rainflow_matrix

    unit = column_unit(load)
    edges = signal_edges(x, 64)
    rm = collect(x, range_edges=edges.ranges, mean_edges=edges.levels).range_mean
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(12, 4.6), layout="constrained")
    if rm is not None:
        im = draw_rainflow_matrix(a1, rm, load, unit)
        a1.set_title(f"{load}: range-mean rainflow matrix of the ride "
                     f"({rm.counts.sum():,g} cycles)", fontsize=10)
        fig.colorbar(im, ax=a1, label="cycles per cell")
    draw_level_crossings(a2, level_crossings(x, 64), load, unit, scale=scale)
    fig.savefig(path, dpi=100)
    plt.close(fig)


def durability_section(loads_csv: Path, plots: Path, *, part_file: Path | None = None,
                       target_km: float = TARGET_KM) -> str:
    """HTML and plots (in ``plots``) of the durability outputs of a loads CSV.

    ``loads_csv`` is what ``replay simulate`` writes (``t_s``, ``speed_mps``
    and the wheel loads). Shows the load spectra of the wheel loads
    extrapolated from the ride's distance to ``target_km`` with their
    damage-equivalent constant amplitudes (Eq. 3.3, beta 5, N_a = 1e6), the
    rainflow matrix and level crossings of the part's load, and the part's
    Miner damage and life (default part: the shipped illustrative example).
    """
    from onboard.csvio import read_csv_columns
    from onboard.durability import (
        EXAMPLE_PART,
        MINER_RULES,
        check_unit,
        collect,
        extrapolate_life,
        load_part,
        ride_distance_m,
    )

    part = load_part(part_file or EXAMPLE_PART)
    cols = read_csv_columns(loads_csv)
    ride_km = ride_distance_m(cols["t_s"], cols["speed_mps"]) / 1000.0
    scale = target_km / ride_km
    loads = [c for c in WHEEL_LOADS if c in cols and np.ptp(cols[c]) > 0]
    load = part.load if part.load in cols else loads[0]
    check_unit(part.sn_curve, load, f"{part_file or EXAMPLE_PART}")
    l_a = _spectra_plot(plots / "spectra.png", cols, loads, scale, target_km)
    _matrix_crossings_plot(plots / "rainflow.png", cols[load], load, scale)
    miner = collect(cols[load], sn_curve=part.sn_curve).miner
    sn = part.sn_curve
    rows = []
    for rule in MINER_RULES:
        d = miner.by_rule(rule) if miner is not None else 0.0
        life = extrapolate_life(d, ride_km, target_km)
        verdict = "passes" if life.damage_at_target < 1.0 else "fails"
        shown = "infinite" if not np.isfinite(life.life) else f"{life.life:,.0f}"
        rows.append(f"<tr><td>Miner {rule}</td><td>{d:.4g}</td>"
                    f"<td>{life.damage_at_target:.3g}</td><td>{shown}</td><td>{verdict}</td></tr>")
    la_text = ", ".join(f"{k} {v:,.0f} N" for k, v in l_a.items())
    unit = sn.unit or "load unit"
    return f"""
<h2>Durability: the design-relevant customer's simulated loads</h2>
<p>The loads of the rebuilt track ridden by the expert rider ({html.escape(loads_csv.name)},
{ride_km:.1f} km), counted with the four-point rainflow method (repeated residue) and
extrapolated to the target distance of {target_km:,.0f} km (every cycle number x
{scale:,.0f}). Dashed: the damage-equivalent constant amplitude L<sub>a</sub> =
(d / N<sub>a</sub>)<sup>1/&beta;</sup> (thesis Eq. 3.3) for N<sub>a</sub> =
{N_EQUIVALENT:.0e} cycles and &beta; = 5 at the target distance: {la_text}.</p>
{_img(plots / 'spectra.png')}
<p>Rainflow matrix of the ride (64 x 64 classes over the signal's range) and level
crossings (DIN 45667, 64 levels at the class mid-points, extrapolated) of {load}.</p>
{_img(plots / 'rainflow.png')}
<h3>Life of {html.escape(part.name or 'the part')} at {target_km:,.0f} km</h3>
<p>S-N curve: S<sub>D</sub> = {sn.amplitude_at_knee:g} {html.escape(unit)} at
N<sub>D</sub> = {sn.cycles_at_knee:.0e}, k = {sn.slope:g}, Haibach k<sub>2</sub> =
{sn.haibach_slope:g}, FKM mean-stress sensitivity M = {sn.mean_stress_sensitivity:g}, load
{load}. Source: {html.escape(part.source or 'not stated')}.</p>
<table><tr><th>rule</th><th>damage of the ride</th><th>damage at {target_km:,.0f} km</th>
<th>life (km)</th><th>at the target</th></tr>
{''.join(rows)}</table>
"""


def equivalent_section(equivalent: dict[str, Any]) -> str:
    """The report's damage-equivalent track: what was selected, the road written, and
    the share of each load's damage that riding the written road really reproduces."""
    head = (f"<p>{equivalent['segments']} segments of 15 m ({equivalent['length_m']:.0f} m "
            f"of {equivalent['total_length_m']:.0f} m, {100 * equivalent['length_share']:.1f} "
            "%) keep at least 90 % of each load's pseudo-damage, counted per segment; "
            f"{'proven optimal' if equivalent['optimal'] else 'best found within the time limit'}."
            "</p>")
    w, ver = equivalent.get("written"), equivalent.get("verified")
    if not w:
        return head
    share = w["length_share"]
    road = (f"<p>Written as one road to ride from start to end, <code>equivalent.crg</code>: "
            f"{w['pieces']} pieces (neighbouring segments merged) joined by {w['joins']} "
            f"continuous transitions ({w['joins_m']:.0f} m), one run-in and one run-out: "
            f"<b>{w['length_m']:.0f} m</b>"
            + (f", {100 * share:.0f} % of the original {w['original_length_m']:.0f} m"
               if share is not None else "") + ".</p>")
    if not ver:
        return head + road + "<p>Not verified.</p>"
    how = equivalent["verification"]
    repair = equivalent.get("repair") or {}
    p_sel = repair.get("p_selected", {})
    rows = "".join(
        f"<tr><td>{html.escape(load)}</td><td>{v['p']:.2f}</td>"
        f"<td>{p_sel.get(load, v['p']):.3f}</td>"
        f"<td>{100 * equivalent['loads'][load]['share']:.1f} %</td>"
        + (f"<td><b>{100 * v['share']:.1f} %</b></td>" if v["share"] is not None else
           "<td>no damage</td>") + f"<td>{100 * v['joins_share']:.1f} %</td>"
        f"<td>{'yes' if v['kept'] else 'NO'}</td></tr>" for load, v in ver.items())
    verdict = ("The promise (share &ge; p, within {tol:g}) holds for every load on the written "
               "road." if how["kept"] else
               "The promise (share &ge; p, within {tol:g}) is <b>not</b> kept for "
               + ", ".join(html.escape(n) for n in how["not_kept"]) + ".").format(
                   tol=how["tolerance"])
    if repair.get("rounds"):
        verdict += (f" The selection was made {repair['rounds'] + 1} times: the loads the "
                    "written road missed were selected again with their p raised (column "
                    "'selected with').")
    return (head + road
            + f"<p>Verified: the built-in load model rode the written road at the segments' "
              f"speeds ({how['duration_s']:.0f} s). Share of the original ride's damage "
              "per load:</p>"
            + "<table><tr><th>load</th><th>promise p</th><th>selected with</th>"
              "<th>per segment</th><th>verified on the road</th><th>joins add</th>"
              f"<th>kept</th></tr>{rows}</table><p>{verdict}</p>")


def check_section(check: list[Any]) -> str:
    """Thesis Table 4.9 on the design-relevant customer's simulated ride: the damage the
    matrices estimate from its class x speed histogram over the damage of its loads
    (:class:`replay.loads.validation.MatrixCheck` per load)."""
    if not check:
        return ""
    rows = "".join(
        f"<tr><td>{html.escape(c.load)}</td><td>{c.measured:.3g}</td>"
        + "".join(f"<td>{c.quotient[s]:.2f}</td>" if s in c.quotient else "<td>-</td>"
                  for s in ("min", "median", "max"))
        + f"<td>{100 * c.uncovered_share:.0f} %</td></tr>" for c in check)
    return ("<h2>Check of the matrices on the simulated ride (thesis Table 4.9)</h2>"
            "<p>The expert rider's simulated loads on the rebuilt track, classified back by the "
            "onboard classifier: the damage the matrices estimate from that ride's class x "
            "speed histogram (Eq. 4.2), divided by the pseudo-damage of its simulated loads. "
            "The thesis measured 1.86 (0.87-4.90) for the front and 2.70 for the rear tyre "
            "force. Seconds in cells without a score (uncovered) add nothing to the "
            "estimate.</p><table><tr><th>load</th><th>damage of the loads</th><th>quotient, "
            "min matrix</th><th>median</th><th>max</th><th>uncovered</th></tr>"
            f"{rows}</table>")


def _coverage_plot(path: Path, rankings: dict[str, Any], customers: list[dict[str, Any]],
                   design: str) -> None:
    from replay.loads.coverage import plot_uncovered_share, uncovered_shares

    load = "fz_front_n" if "fz_front_n" in rankings else next(iter(rankings))
    rows = uncovered_shares(rankings[load], {c["vehicle_id"]: float(c.get("classified_s", 0))
                                             for c in customers})
    plot_uncovered_share(path, rows, load=load, design_relevant=design)


def persona_comparison(rankings: dict[str, Any], persona_of: dict[str, str],
                       pairs: tuple[tuple[str, str], ...] = (("sporty", "commuter"),)
                       ) -> list[str]:
    """One sentence per kind of matrix: the median damage score of each persona of
    ``pairs`` in the ranking of the kind's first load (``rankings[load]`` as
    ``GET /v1/ranking`` gives it), and whether the first persona ranks above the second
    (the plausibility check of issue 20: sporty above commuter laterally and
    longitudinally). A persona without customers is said to be missing."""
    lines = []
    seen: set[str] = set()
    for load, r in rankings.items():
        kind = r.get("kind", "vertical")
        if kind in seen:
            continue
        seen.add(kind)
        by: dict[str, list[float]] = {}
        for c in r["customers"]:
            if c["damage_score"] is not None:
                by.setdefault(persona_of.get(c["vehicle_id"], "?"), []).append(c["damage_score"])
        for hi, lo in pairs:
            if hi not in by or lo not in by:
                missing = " and ".join(p for p in (hi, lo) if p not in by)
                lines.append(f"{kind} ({load}): no {missing} customer to compare")
                continue
            a, b = float(np.median(by[hi])), float(np.median(by[lo]))
            verdict = "above" if a > b else "NOT above"
            ratio = f", x{a / b:.3g}" if b > 0 else ""
            lines.append(f"{kind} ({load}): {hi} median score {a:.3g} {verdict} {lo} "
                         f"{b:.3g}{ratio}")
    return lines


def write_report(out: Path, *, customers: list[dict[str, Any]], rankings: dict[str, Any],
                 design: str, profile: dict[str, Any], equivalent: dict[str, Any],
                 track_dir: Path, seed_dir: Path, loads_csv: Path, wall_s: float,
                 percentile: float, check: list[Any] | None = None,
                 longitudinal: dict[str, Any] | None = None) -> Path:
    """Write ``out/report.html`` and its plots; return the page's path. ``longitudinal``:
    the design-relevant customer's longitudinal histogram (the customer detail's), drawn
    beside the profile's vertical and lateral ones."""
    persona_of = {c["vehicle_id"]: c["persona"] for c in customers}
    design_per_load = {load: r["design_relevant"]["vehicle_id"] for load, r in rankings.items()}
    leaders: dict[str, str] = {}  # kind -> its first load, which names its design customer
    for load, r in rankings.items():
        leaders.setdefault(r.get("kind", "vertical"), load)
    design_by_kind = {kind: {"load": load, "vehicle_id": design_per_load[load],
                             "persona": persona_of.get(design_per_load[load], "?")}
                      for kind, load in leaders.items()}
    comparison = persona_comparison(rankings, persona_of)
    plots = out / "plots"
    plots.mkdir(exist_ok=True)
    _ranking_plot(plots / "ranking.png", {load: rankings[load] for load in leaders.values()},
                  persona_of, design_per_load)
    _coverage_plot(plots / "uncovered.png", rankings, customers, design)
    _histogram_plot(plots / "histograms.png", profile, longitudinal)
    _equivalent_plot(plots / "equivalent.png", loads_csv, equivalent)
    durability = durability_section(loads_csv, plots)
    first = next(iter(rankings.values()))
    by_id = {load: {c["vehicle_id"]: c for c in r["customers"]} for load, r in rankings.items()}
    rows = []
    for c in sorted(customers, key=lambda c: by_id["fz_front_n"][c["vehicle_id"]]["rank"]):
        cells = "".join(
            f"<td>{by_id[load][c['vehicle_id']]['damage_score']:.3g} "
            f"(#{by_id[load][c['vehicle_id']]['rank']})</td>" for load in rankings)
        mark = ' class="design"' if c["vehicle_id"] == design else ""
        rows.append(f"<tr{mark}><td>{html.escape(c['vehicle_id'])}</td><td>{c['persona']}</td>"
                    f"<td>{c['km']:.1f}</td><td>{100 * c['accuracy']:.1f} %</td>"
                    f"<td>{c['frames']:,}</td><td>{c['dropped']}</td>{cells}</tr>")
    head = "".join(f"<th>{load}</th>" for load in rankings)
    dr_rows = "".join(
        f"<tr><td>{r.get('kind', 'vertical')}</td><td>{load}</td>"
        f"<td>{html.escape(r['design_relevant']['vehicle_id'])}</td>"
        f"<td>{persona_of.get(r['design_relevant']['vehicle_id'], '?')}</td>"
        f"<td>{r['design_relevant']['damage_score']:.4g}</td></tr>"
        for load, r in rankings.items())
    kind_rows = "".join(
        f"<tr><td>{kind}</td><td>{d['load']}</td><td>{html.escape(d['vehicle_id'])}</td>"
        f"<td>{d['persona']}</td></tr>" for kind, d in design_by_kind.items())
    comparison_items = "".join(f"<li>{html.escape(line)}</li>" for line in comparison)
    matrix_imgs = "".join(_img(out / "matrices" / name) for name in (
        "matrices.png", "matrices-lateral.png", "matrices-longitudinal.png")
        if (out / "matrices" / name).exists())
    speed_imgs = "".join(_img(p) for p in sorted(track_dir.glob("speed-*.png")))
    page = f"""<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>motoprofile demo report</title>
<style>
body {{ font-family: system-ui, sans-serif; margin: 2em auto; max-width: 1300px; color: #222; }}
table {{ border-collapse: collapse; margin: 1em 0; font-size: 0.9em; }}
td, th {{ border: 1px solid #ccc; padding: 0.25em 0.6em; text-align: right; }}
td:first-child, td:nth-child(2) {{ text-align: left; }}
tr.design {{ background: #fde0dd; font-weight: bold; }}
img {{ max-width: 100%; display: block; margin: 0.5em 0 1.5em; }}
</style></head><body>
<h1>motoprofile demo report</h1>
<p>{len(customers)} simulated customers rode synthetic roads of known ISO 8608 class; each
bike's CAN frames were classified live by an onboard unit and uploaded to the fleet service,
which ranked them with damage-score matrices from the built-in load model. The
design-relevant customer at the {percentile:g}th percentile (nearest rank) of the front tyre
load is <b>{html.escape(design)}</b> ({persona_of.get(design, '?')}). Wall time
{wall_s:.0f} s.</p>
<h2>Design-relevant customer per kind</h2>
<p>Vertical matrices score the class x speed histogram (thesis Eq. 4.2), lateral ones the
curvature x speed histogram (Eq. 5.6, the thesis' standard curve in every cell, ridden by the
built-in quasi-steady cornering model), longitudinal ones the acceleration x speed histogram
the onboard unit computes from the speed signal (a standard braking or acceleration per
cell).</p>
<table><tr><th>kind</th><th>load</th><th>customer</th><th>persona</th></tr>
{kind_rows}</table>
<p>Plausibility on the personas (median damage score per persona):</p>
<ul>{comparison_items}</ul>
<h2>Design-relevant customer per load</h2>
<table><tr><th>kind</th><th>load</th><th>customer</th><th>persona</th><th>damage score</th></tr>
{dr_rows}</table>
<h2>Customers</h2>
<table><tr><th>customer</th><th>persona</th><th>km</th><th>classified correctly</th>
<th>CAN frames</th><th>dropped</th>{head}</tr>
{''.join(rows)}</table>
<p>Damage scores are d_tot = &sum; n_ij d_ij (thesis Eq. 4.2, 5.6) in N<sup>5</sup>; "(#k)" is the
rank. Seconds in cells outside the service range are reported by the fleet as uncovered
exposure ({sum(c['uncovered_seconds'] for c in first['customers']):.0f} s in all for
{first['load']}).</p>
{_img(plots / 'ranking.png')}
<p>Whom the ranking cannot judge: each customer's share of classified riding time in matrix
cells without a damage score (special and misuse region), in rank order.</p>
{_img(plots / 'uncovered.png')}
<h2>{html.escape(design)}: class, curvature and longitudinal acceleration x speed</h2>
{_img(plots / 'histograms.png')}
<h2>Damage-score matrices (built-in model)</h2>
{matrix_imgs}
<h2>Rebuilt road: elevation and PSD against the ISO classes</h2>
{_img(seed_dir / 'road.png')}
<h2>Trajectory and speed profiles per rider</h2>
{_img(track_dir / 'trajectory.png')}{speed_imgs}
{check_section(check or [])}
<h2>Damage-equivalent track</h2>
{equivalent_section(equivalent)}
{_img(plots / 'equivalent.png')}
{durability}
</body></html>
"""
    path = out / "report.html"
    path.write_text(page, encoding="utf-8")
    (out / "summary.json").write_text(json.dumps({
        "design_relevant": design_per_load, "design_relevant_by_kind": design_by_kind,
        "persona_comparison": comparison, "percentile": percentile,
        "customers": customers, "equivalent": {k: equivalent.get(k) for k in (
            "segments", "length_m", "length_share", "optimal", "written_length_m",
            "verified", "verification", "repair")}, "wall_s": wall_s,
        "check": {c.load: {"quotient": c.quotient, "uncovered_share": c.uncovered_share}
                  for c in check or []}},
        default=str, indent=2))
    return path
