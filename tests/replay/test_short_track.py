"""The damage-equivalent short track as one road: merges, joins, one run-in/out, verification.

Issue 14, item 3: selection x written road at several sizes and seeds.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from motoprofile.cli import main
from replay.crg import read_crg
from replay.loads import LoadModel
from replay.short_track import (
    Piece,
    ShortTrackError,
    TrackSource,
    layout_short_track,
    merge_segments,
    verify_short_track,
)

WHEELBASE_M = LoadModel.default().vehicle.wheelbase_m


def _source(name: str, length_m: float, seed: int, speed_mps: float | None = 15.0,
            ds_m: float = 0.05) -> TrackSource:
    from replay.road import ClassLayout, RoadGenerator, RoadSettings

    layout = ClassLayout(boundaries_m=np.array([0.0, length_m]), class_index=np.array([2]))
    z = RoadGenerator(layout, RoadSettings(method="fft", ds_m=ds_m), seed=seed).elevation_m()
    s = np.arange(z.size) * ds_m
    if speed_mps is None:
        return TrackSource(name, s, z)
    ride_s = np.linspace(0.0, s[-1] - WHEELBASE_M, 200)
    return TrackSource(name, s, z, ride_s, speed_mps + 5.0 * np.sin(ride_s / 40.0))


def _steps(z: np.ndarray) -> tuple[float, float]:
    """Largest |first difference| and |second difference| of a profile, m."""
    return float(np.max(np.abs(np.diff(z)))), float(np.max(np.abs(np.diff(z, 2))))


def test_neighbours_merge_and_other_tracks_do_not() -> None:
    keys = [{"track": "a", "segment": k} for k in ("0", "1", "2", "5")] + [
        {"track": "b", "segment": "6"}, {"track": "b", "segment": "7"}]
    pieces = merge_segments(keys, 15.0, {"a": 100.0, "b": 112.0})
    assert [(p.track, p.segments, p.start_m, p.end_m) for p in pieces] == [
        ("a", ("0", "1", "2"), 0.0, 45.0), ("a", ("5",), 75.0, 90.0),
        ("b", ("6", "7"), 90.0, 112.0)]  # b's ride ends at 112 m: its last segment is short
    with pytest.raises(ShortTrackError, match="not a segment number"):
        merge_segments([{"track": "a", "segment": "x"}], 15.0, {"a": 10.0})


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_joins_have_no_steps_in_height_or_slope(seed: int) -> None:
    # Pieces of two class-C roads with different speeds: every boundary of
    # a piece, join, run-in or run-out is no steeper (first difference) and
    # bends no harder (second difference) than the roads themselves.
    srcs = {"a": _source("a", 600.0, seed), "b": _source("b", 400.0, seed + 50, 25.0)}
    k = 20 + 3 * seed
    pieces = [Piece("a", ("3",), 45.0, 60.0), Piece("a", ("10", "11"), 150.0, 180.0),
              Piece("b", ("0",), 0.0, 15.0), Piece("b", ("25",), 375.0, 398.4),
              Piece("a", (str(k),), 15.0 * k, 15.0 * k + 15.0)]
    short = layout_short_track(pieces, srcs, 0.05, WHEELBASE_M, accel_mps2=3.0)
    step_max, bend_max = max(_steps(s.road_z_m)[0] for s in srcs.values()), max(
        _steps(s.road_z_m)[1] for s in srcs.values())
    z = short.z_m
    eps = 1e-12  # rounding of the heights shifted level at the joins, m
    for span in short.spans[1:]:
        b = round(span.start_m / short.ds_m)
        assert abs(z[b] - z[b - 1]) <= step_max + eps
        assert abs(z[b + 1] - 2 * z[b] + z[b - 1]) <= bend_max + eps
    assert _steps(z)[0] <= step_max + eps and _steps(z)[1] <= bend_max + eps
    # Written length = selected + joins + one run-in + one run-out, exactly.
    kinds = [s.kind for s in short.spans]
    assert kinds[0] == "run-in" and kinds[-1] == "run-out" and kinds.count("run-in") == 1
    assert kinds.count("join") == len(pieces) - 1
    assert short.length_m == pytest.approx(sum(s.end_m - s.start_m for s in short.spans),
                                           abs=1e-9)
    assert short.span_length_m("piece") == pytest.approx(sum(p.length_m for p in pieces),
                                                         abs=0.05 * len(pieces))
    # A join is one wheelbase of the road after the piece, then the fade, and
    # long enough to change speed at 3 m/s^2 (15 -> 25 m/s: 66.7 m).
    joins = [s for s in short.spans if s.kind == "join"]
    assert all(s.end_m - s.start_m >= WHEELBASE_M + 5.0 - 0.05 for s in joins)
    assert max(s.end_m - s.start_m for s in joins) >= (25.0**2 - 15.0**2) / 6.0 - 1.0


def test_a_join_is_the_road_itself_where_that_is_shorter() -> None:
    # Two pieces 15 m apart on one track with the speed changing by 2 m/s
    # over the gap: a join would need (17^2 - 15^2) / (2 * 1) = 32 m, the
    # road between is 15 m: it is ridden as it is, so the written road
    # there equals the original road.
    src = _source("a", 300.0, 4)
    pieces = [Piece("a", ("2",), 30.0, 45.0), Piece("a", ("4",), 60.0, 75.0)]
    short = layout_short_track(pieces, {"a": src}, 0.05, WHEELBASE_M, accel_mps2=0.05)
    join = next(s for s in short.spans if s.kind == "join")
    assert join.end_m - join.start_m == pytest.approx(15.0)
    first = short.spans[1]
    k0 = round(first.start_m / 0.05)
    np.testing.assert_allclose(np.diff(short.z_m[k0:k0 + 900]), np.diff(src.road_z_m[600:1500]),
                               atol=1e-12)


def test_verification_of_the_whole_track_is_the_track_itself() -> None:
    # Every segment selected and ridden at a constant speed: the short road
    # is the original road between a run-in and a run-out, so it reproduces
    # the original damage (the flat run-in/out add nothing but the start and
    # stop of the ride) and the joins add nothing.
    src = _source("a", 300.0, 7)
    s = np.arange(src.road_z_m.size) * 0.05
    model = LoadModel.default()
    from replay.loads import simulate_loads

    t_end = (300.0 - WHEELBASE_M) / 15.0
    orig = simulate_loads(model, s, src.road_z_m, np.array([0.0, t_end]),
                          np.array([15.0, 15.0]), out_fs_hz=200.0, until_road_end=True)
    ride_s = orig.columns["s_m"]
    src = TrackSource("a", s, src.road_z_m, ride_s, orig.columns["speed_mps"])
    keys = [{"track": "a", "segment": str(k)} for k in range(20)]
    pieces = merge_segments(keys, 15.0, {"a": float(ride_s[-1])})
    assert len(pieces) == 1
    short = layout_short_track(pieces, {"a": src}, 0.05, WHEELBASE_M)
    checks, _ = verify_short_track(short, short.z_m, model, [orig.columns],
                                   {"fz_front_n": 0.9, "fs_rear_n": 0.9}, fs_hz=200.0)
    for c in checks:
        assert c.share == pytest.approx(1.0, abs=0.03) and c.kept
        assert abs(c.joins_share) < 0.03


@pytest.mark.parametrize(("length_km", "seed"), [(0.6, 0), (0.6, 1), (2.0, 2), (2.0, 3)])
def test_selection_by_written_road(tmp_path: Path, capsys, length_km: float,
                                   seed: int) -> None:
    # The user's chain: replay track -> replay simulate -> replay equivalent
    # -o short.crg --json, at several sizes and seeds, riders in turn.
    pycrg = pytest.importorskip("pycrg", reason="pycrg (test-only) checks the written CRG")
    from testsupport.synthetic_profiles import synthetic_profile

    from replay.riders import builtin_rider
    from replay.run import TrackOptions, write_track
    from replay.track import track_from_profile

    rider = builtin_rider(("beginner", "advanced", "expert")[seed % 3])
    track = track_from_profile(synthetic_profile(length_km, seed=seed, log_km=1.5))
    write_track(track, [rider], [0], tmp_path / "out", TrackOptions(plots=False))
    seed_dir = tmp_path / "out" / "seed-0"
    loads = tmp_path / "loads.csv"
    assert main(["replay", "simulate", str(seed_dir / "road.crg"), "--speed",
                 str(seed_dir / f"speed-{rider.name}.csv"), "-o", str(loads),
                 "--fs-hz", "200"]) == 0
    capsys.readouterr()
    short = tmp_path / "short.crg"
    assert main(["replay", "equivalent", "--track", f"{loads}@{seed_dir / 'road.crg'}",
                 "--segment-m", "15", "--p", "0.9", "-o", str(short), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    w = doc["written"]
    # Written length = selected length + joins + one run-in/out, and the
    # file holds exactly that (the official OpenCRG library, with its check).
    u_min, u_max = pycrg.DataSet.open(str(short), check=True).u_range()
    assert u_max - u_min == pytest.approx(doc["written_length_m"], abs=1e-6)
    assert doc["written_length_m"] == pytest.approx(
        w["selected_m"] + w["joins_m"] + w["run_in_m"] + w["run_out_m"], abs=1e-6)
    assert w["selected_m"] == pytest.approx(doc["length_m"], abs=0.05 * w["pieces"])
    # Neighbours merged: as many pieces as runs of adjacent selected segments.
    idx = np.array([int(k["segment"]) for k in doc["selected"]])
    assert w["pieces"] == 1 + int(np.sum(np.diff(idx) != 1)) == len(w["layout"])
    assert w["joins"] == w["pieces"] - 1
    assert w["run_in_m"] == pytest.approx(10.0 + 5.0)
    # Never longer than the original road plus one run-in and run-out: a
    # join is never longer than the road it stands for.
    original = read_crg(seed_dir / "road.crg")
    assert doc["written_length_m"] <= original.length_m + w["run_in_m"] + w["run_out_m"]
    # No steps: nowhere steeper or more sharply bent than the original road.
    z = read_crg(short).elevation_m[:, 0]
    zo = original.elevation_m[:, 0]
    eps = 1e-6  # float32 heights in both files, m
    assert _steps(z)[0] <= _steps(zo)[0] + eps and _steps(z)[1] <= _steps(zo)[1] + eps
    # Verified share reported for every load, kept as the tolerance says.
    tol = doc["verification"]["tolerance"]
    assert set(doc["verified"]) == set(doc["p"])
    for load, v in doc["verified"].items():
        if v["share"] is None:  # no damage to keep: the original rides vary by < 1 mN
            assert load.startswith("fx_") and v["kept"]
            continue
        assert v["d_short"] > 0 and v["d_original"] > 0
        assert v["share"] == pytest.approx(v["d_short"] / v["d_original"], rel=1e-12)
        assert v["kept"] == (v["share"] >= doc["p"][load] - tol)
    assert doc["verification"]["kept"] == all(v["kept"] for v in doc["verified"].values())
    # The curves come along: on every piece the written reference line bends as the
    # original did there (the load model corners on both alike).
    written_c = np.nan_to_num(read_crg(short).curvature_1pm)
    original_c = np.nan_to_num(original.curvature_1pm)
    du = read_crg(short).du_m
    for piece in w["layout"]:
        n = round((piece["to_m"] - piece["from_m"]) / du) - 2
        at = round(piece["at_m"] / du) + 1
        src = round(piece["from_m"] / original.du_m) + 1
        np.testing.assert_allclose(written_c[at:at + n], original_c[src:src + n], atol=2e-4)
    if np.max(np.abs(original_c)) > 0.01:
        assert np.max(np.abs(written_c)) > 0.005


def test_curves_are_laid_out_with_the_road_and_fade_over_the_joins() -> None:
    # A road bent at 0.02 1/m from 100 to 200 m, entered and left over 10 m
    # clothoids (curvature linear in distance, as replay's tracks are): a piece
    # inside the curve keeps it, a straight piece stays straight, and the
    # curvature fades over the join and the run-in/out as smoothly as the
    # elevation (no jump of heading rate).
    src = _source("a", 300.0, 4)
    c = 0.02 * np.clip(np.minimum(src.road_s_m - 90.0, 210.0 - src.road_s_m) / 10.0, 0, 1)
    src = TrackSource("a", src.road_s_m, src.road_z_m, src.ride_s_m, src.ride_speed_mps,
                      road_c_1pm=c)
    pieces = [Piece("a", ("3", "4"), 30.0, 60.0), Piece("a", ("8", "9"), 120.0, 150.0)]
    short = layout_short_track(pieces, {"a": src}, 0.05, WHEELBASE_M)
    assert short.curvature_1pm is not None and short.curvature_1pm.shape == short.z_m.shape
    spans = [sp for sp in short.spans if sp.kind == "piece"]
    grid = np.arange(short.z_m.size) * short.ds_m
    first = (grid >= spans[0].start_m) & (grid < spans[0].end_m)
    second = (grid >= spans[1].start_m) & (grid < spans[1].end_m)
    assert np.all(short.curvature_1pm[first] == 0.0)
    np.testing.assert_allclose(short.curvature_1pm[second], 0.02)
    assert short.curvature_1pm[0] == 0.0 and short.curvature_1pm[-1] == 0.0
    # The join fades from 0 to 0.02 by a raised cosine over the 5 m fade: no step.
    assert np.max(np.abs(np.diff(short.curvature_1pm))) < 0.02 / 50
    # The heading is the curvature integrated: 0.02 1/m over the 30 m piece turns 0.6 rad.
    turn = short.heading_rad(spans[1].end_m, 1.0, 1)[0] - short.heading_rad(
        spans[1].start_m, 1.0, 1)[0]
    assert turn == pytest.approx(0.02 * 30.0, rel=1e-3)
    # A straight source lays out no curvature at all.
    straight = layout_short_track(pieces, {"a": _source("a", 300.0, 4)}, 0.05, WHEELBASE_M)
    assert straight.curvature_1pm is None


def test_a_promise_the_written_road_misses_is_repaired(tmp_path: Path, capsys) -> None:
    # 1 km, seed 3, the expert rider: segment damages miss the long cycles of
    # hard braking, so the first short road keeps only 0.59 of fx_rear_n and
    # 0.82 of fs_front_n (p = 0.9). With --repair the selection is made again
    # with those loads' p raised, until the written road keeps every promise.
    from testsupport.synthetic_profiles import synthetic_profile

    from replay.riders import builtin_rider
    from replay.run import TrackOptions, write_track
    from replay.track import track_from_profile

    rider = builtin_rider("expert")
    track = track_from_profile(synthetic_profile(1.0, seed=3, log_km=1.5))
    write_track(track, [rider], [0], tmp_path / "out", TrackOptions(plots=False))
    road = tmp_path / "out" / "seed-0" / "road.crg"
    loads = tmp_path / "loads.csv"
    assert main(["replay", "simulate", str(road), "--speed",
                 str(road.parent / "speed-expert.csv"), "-o", str(loads), "--fs-hz", "200"]) == 0
    capsys.readouterr()
    docs = {}
    for rounds in (0, 3):
        assert main(["replay", "equivalent", "--track", f"{loads}@{road}", "--segment-m", "15",
                     "--p", "0.9", "-o", str(tmp_path / f"short-{rounds}.crg"), "--json",
                     "--repair", str(rounds)]) == 0
        docs[rounds] = json.loads(capsys.readouterr().out)
    short = docs[0]["verification"]["not_kept"]
    assert short and docs[0]["repair"] == {"rounds": 0, "max_rounds": 0,
                                           "p_selected": docs[0]["p"]}
    fixed = docs[3]
    assert fixed["verification"]["kept"] and 1 <= fixed["repair"]["rounds"] <= 3
    assert fixed["p"] == docs[0]["p"]  # the promise is the user's p ...
    for load, p_sel in fixed["repair"]["p_selected"].items():  # ... raised where it fell short
        assert (p_sel > fixed["p"][load]) == (load in short)
        assert fixed["verified"][load]["share"] >= fixed["p"][load] - 0.05
    # Keeping the promise costs road, and it is said in the text output too.
    assert fixed["written_length_m"] > docs[0]["written_length_m"]
    assert main(["replay", "equivalent", "--track", f"{loads}@{road}", "--segment-m", "15",
                 "--p", "0.9", "-o", str(tmp_path / "short-text.crg")]) == 0
    text = capsys.readouterr().out
    assert "selected again" in text and "holds on the written road for every load" in text
