"""Shared fixtures: the demo bus and a short simulated ride on it."""

from __future__ import annotations

import pytest

from onboard.can.dbc import DEMO_DBC, DEMO_SIGNAL_MAP, load_dbc, load_signal_map
from onboard.can.synth import ride_frames
from onboard.simulation.ride import Leg, scenario_ride
from onboard.vehicle import default_vehicle

#: Bus time of the first sample of the test rides (2026-05-01T08:30:00Z).
START_S = 1777624200.0


@pytest.fixture(scope="session")
def demo_db():
    return load_dbc(DEMO_DBC)


@pytest.fixture(scope="session")
def demo_map(demo_db):
    return load_signal_map(DEMO_SIGNAL_MAP, demo_db)


@pytest.fixture(scope="session")
def vehicle():
    return default_vehicle()


@pytest.fixture(scope="session")
def short_ride(vehicle):
    """About 40 s: a C road with curves, from standstill to standstill."""
    return scenario_ride(vehicle, [Leg(350, "C", 12.0, curve_radius_m=60.0,
                                       curve_length_m=60.0, curve_spacing_m=150.0)], seed=11)


@pytest.fixture(scope="session")
def short_frames(short_ride, demo_db):
    return ride_frames(short_ride, demo_db, start_s=START_S)
