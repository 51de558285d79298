"""``motoprofile demo``: end to end at a small size (the report agrees with the database),
its playback rules per bus, and the real-time playback it uses on SocketCAN."""

from __future__ import annotations

import json
from pathlib import Path

import msgpack  # noqa: F401  python-can's udp_multicast needs it: a hard dependency, never skipped
import numpy as np
import pytest

from motoprofile.cli import main
from motoprofile.playback import FAST_SPEED_FACTOR, Playback, playback_for, ride_customer


@pytest.mark.slow
@pytest.mark.parametrize(("n_customers", "hours", "seed"), [(3, 0.03, 1), (4, 0.05, 2)])
def test_demo_small_end_to_end(tmp_path: Path, capsys, n_customers: int, hours: float,
                               seed: int) -> None:
    from fastapi.testclient import TestClient

    from fleet.app import create_app
    from fleet.settings import Settings

    out, data = tmp_path / "out", tmp_path / "fleet"
    assert main(["demo", "--out", str(out), "--customers", str(n_customers), "--hours",
                 str(hours), "--seeds", "1", "--seed", str(seed), "--fleet-data",
                 str(data)]) == 0
    text = capsys.readouterr().out
    assert "[6/6] report" in text and "design-relevant" in text
    summary = json.loads((out / "summary.json").read_text())
    page = (out / "report.html").read_text()
    assert page.count("data:image/png;base64,") >= 6  # self-contained, plots embedded
    # Ask the stored fleet database again, through the API, with a new token.
    url = f"sqlite:///{data / 'fleet.db'}"
    assert main(["fleet", "token", "create", "--scope", "analyst", "--database", url]) == 0
    token = capsys.readouterr().out.strip()
    with TestClient(create_app(Settings(database_url=url))) as client:
        for load, vehicle in summary["design_relevant"].items():
            r = client.get("/v1/ranking", params={"load": load, "percentile": 95},
                           headers={"Authorization": f"Bearer {token}"})
            assert r.status_code == 200
            assert r.json()["design_relevant"]["vehicle_id"] == vehicle
            assert vehicle in page
        customers = client.get("/v1/customers", headers={"Authorization": f"Bearer {token}"})
        assert customers.status_code == 200
    # Every simulated customer was classified live and uploaded, and classified well.
    assert len(summary["customers"]) == n_customers
    for c in summary["customers"]:
        assert c["dropped"] == 0 and c["accuracy"] >= 0.95
    assert (out / "equivalent.crg").stat().st_size > 1000
    eq = summary["equivalent"]
    assert eq["segments"] >= 1
    # The demo says how long the written road really is and what riding it reproduces.
    written = json.loads((out / "equivalent.json").read_text())
    assert eq["written_length_m"] == written["written_length_m"] > 0
    assert f"written as a {eq['written_length_m']:.0f} m road" in text
    assert set(eq["verified"]) == set(written["p"])
    assert "verified on the written road" in text and "verified on the road" in page
    # Thesis Table 4.9 on the design-relevant customer's simulated ride (issue 16, item 4):
    # the vertical tyre-force quotients within 0.5 .. 3, printed and in the report.
    assert "Table 4.9 check" in text and "Table 4.9" in page
    for load in ("fz_front_n", "fz_rear_n"):
        assert 0.5 <= summary["check"][load]["quotient"]["median"] <= 3.0, summary["check"]
    for load, v in eq["verified"].items():
        assert v["share"] is None or f"{load} {100 * v['share']:.0f} %" in text
    # Issue 20: all three kinds of matrix are built, stored and ranked; the design-relevant
    # customer of each kind is printed and in the report, as the fleet names it.
    by_kind = summary["design_relevant_by_kind"]
    assert set(by_kind) == {"vertical", "lateral", "longitudinal"}
    for kind, d in by_kind.items():
        assert summary["design_relevant"][d["load"]] == d["vehicle_id"]
        assert f"{kind:>12} {d['load']:>11}: design-relevant {d['vehicle_id']}" in text
    assert "Design-relevant customer per kind" in page and page.count("data:image/png") >= 8
    if n_customers >= 4:  # one customer of each persona: the sporty rider above the commuter
        for kind in ("lateral", "longitudinal"):
            (line,) = [x for x in summary["persona_comparison"] if x.startswith(kind)]
            assert " above commuter" in line and "NOT" not in line, line


def test_top_level_help(capsys) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    assert "demo" in out and "onboard" in out and "fleet" in out and "replay" in out


def test_playback_rules_per_bus() -> None:
    from onboard.errors import ConfigError

    fast = playback_for("virtual", None)
    assert (fast.speed_factor, fast.options, fast.note) == (
        FAST_SPEED_FACTOR, {"preserve_timestamps": True}, "")
    assert fast.bus(0) != fast.bus(1)  # one virtual channel per customer
    assert playback_for("virtual", 25.0).speed_factor == 25.0
    real = playback_for("socketcan:vcan0", None)
    assert real.speed_factor == 1.0 and real.options == {} and "real time" in real.note
    assert real.bus(0) == real.bus(1) == "socketcan:vcan0"  # one after the other
    assert playback_for("socketcan:vcan0", 1.0) == real
    with pytest.raises(ConfigError, match="stamps frames on arrival"):
        playback_for("socketcan:vcan0", 400.0)
    with pytest.raises(ConfigError, match="name the channel"):
        playback_for("socketcan", None)
    with pytest.raises(ConfigError, match="positive"):
        playback_for("virtual", 0.0)


def test_demo_refuses_a_fast_socketcan_playback(tmp_path: Path, capsys) -> None:
    assert main(["demo", "--bus", "socketcan:vcan0", "--speed-factor", "10",
                 "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "stamps frames on arrival" in err and "Traceback" not in err
    assert not (tmp_path / "out").exists()  # refused before any work


def test_real_time_playback_stamped_on_arrival_is_paced(tmp_path: Path) -> None:
    """Real-time playback (speed factor 1, frames stamped by the bus when sent, as the kernel
    does on SocketCAN) on python-can's virtual bus: the onboard unit receives every frame in
    order, stamped by the bus and spread over the ride's own duration (at 400x it would be
    squeezed into 1/400 of it), and classifies an uncompressed ride."""
    from onboard.can.dbc import DEMO_DBC, load_dbc
    from onboard.can.mcap_format import read_recording
    from onboard.can.synth import ride_frames
    from onboard.simulation.ride import Leg, scenario_ride
    from onboard.vehicle import default_vehicle

    legs, seed, t0_s = [Leg(10.0, "C", 4.0)], 4, 1.0e9  # t0: far from the wall clock
    playback = Playback("virtual", "t-demo-real-time", {"preserve_timestamps": False}, 1.0)
    info = ride_customer("rt-001", legs, seed, playback, playback.bus(0), tmp_path, t0_s)
    ride = scenario_ride(default_vehicle(), legs, seed=seed)
    due = ride_frames(ride, load_dbc(DEMO_DBC), start_s=t0_s)
    got = read_recording(sorted((tmp_path / "rt-001" / "mcap").glob("*.mcap"))).frames
    n = len(got)
    assert info["sent"] == len(due) and info["dropped"] == 0 and info["frames"] == n
    # Every frame up to "ignition off" (the rest of that second may be unread), in order.
    assert int(np.searchsorted(due.t_s, t0_s + ride.speed_mps.size / ride.fs_hz)) <= n
    np.testing.assert_array_equal(got.arbitration_id, due.arbitration_id[:n])
    np.testing.assert_array_equal(got.data, due.data[:n])
    # Stamped by the bus on arrival (wall clock), in order, spread like the ride.
    assert abs(got.t_s[0] - t0_s) > 1e7
    assert np.all(np.diff(got.t_s) >= 0)
    due_span_s = float(due.t_s[n - 1] - due.t_s[0])
    assert due_span_s > 5.0 and got.t_s[-1] - got.t_s[0] >= 0.9 * due_span_s
    assert info["seconds"] >= int(due_span_s) - 1
    assert len(list((tmp_path / "rt-001" / "spool").rglob("*.json*"))) == 1


def test_bike_in_a_child_process_on_a_bus_that_stamps_on_arrival(tmp_path: Path) -> None:
    """The path --bus socketcan:vcan0 takes, on udp_multicast over the loopback (frames
    stamped on arrival too, across processes): the bike is an 'onboard simulate' child
    that draws the same ride from the legs and seed, in real time; the unit classifies it
    and the seconds match the truth."""
    from onboard.can.dbc import DEMO_DBC, load_dbc
    from onboard.can.mcap_format import read_recording
    from onboard.can.synth import ride_frames
    from onboard.simulation.ride import Leg, scenario_ride
    from onboard.vehicle import default_vehicle

    legs, seed = [Leg(100.0 / 3.0, "C", 7.7, 150.0)], 7
    playback = playback_for("udp_multicast:239.74.163.17", None)
    assert playback.options == {"loopback": True} and playback.speed_factor == 1.0
    info = ride_customer("child-001", legs, seed, playback, playback.bus(0), tmp_path, 0.0)
    due = ride_frames(scenario_ride(default_vehicle(), legs, seed=seed), load_dbc(DEMO_DBC),
                      start_s=0.0)
    got = read_recording(sorted((tmp_path / "child-001" / "mcap").glob("*.mcap"))).frames
    n = len(got)
    assert info["sent"] == len(due) and info["dropped"] == 0 and info["frames"] == n > 0
    # The child drew exactly the parent's ride (legs passed as exact decimal text).
    np.testing.assert_array_equal(got.arbitration_id, due.arbitration_id[:n])
    np.testing.assert_array_equal(got.data, due.data[:n])
    assert got.t_s[-1] - got.t_s[0] >= 0.9 * float(due.t_s[n - 1] - due.t_s[0])
    assert info["seconds"] >= int(info["duration_s"]) - 1 and info["accuracy"] == 1.0
