"""Tests of onboard.simulation.ride: a scenario ride is the same ride for a seed."""

from __future__ import annotations

import numpy as np
import pytest

from onboard.simulation.ride import Leg, scenario_ride
from onboard.vehicle import default_vehicle

# A scenario ride before the simulator moved out of onboard.testing and its
# road generator was shared with replay (computed at commit f19ad9c): samples
# of every channel and their rms. Travel and speed are quantised (0.1 mm,
# 0.01 m/s), so they must be equal; 1e-12 allows rounding only.
_IDX = np.linspace(0, 17474, 9).astype(int)
_REFERENCE = {
    "susp_front_m": ([0.045, 0.0447, 0.049, 0.0483, 0.0327, 0.0512, 0.0521, 0.0395, 0.045],
                     0.04592093249490603),
    "susp_rear_m": ([0.0549, 0.0593, 0.0512, 0.0612, 0.06, 0.0518, 0.0889, 0.0612, 0.055],
                    0.0559351618308331),
    "speed_mps": ([0.0, 11.88, 20.0, 20.0, 12.0, 12.0, 12.0, 12.0, 0.0], 13.869757355850078),
}


def test_scenario_ride_is_unchanged_for_a_seed() -> None:
    ride = scenario_ride(default_vehicle(), [Leg(600.0, "B", 20.0),
                                             Leg(500.0, "D", 12.0, curve_radius_m=80.0)], seed=3)
    assert ride.speed_mps.size == 17475
    for name, (samples, rms) in _REFERENCE.items():
        x = getattr(ride, name)
        np.testing.assert_allclose(x[_IDX], samples, rtol=0, atol=1e-12, err_msg=name)
        assert float(np.sqrt(np.mean(x**2))) == pytest.approx(rms, rel=1e-12), name
    # Lean in the 80 m curves at 12 m/s: atan(v^2 / (r g)), the largest 0.1815 rad.
    assert float(np.max(ride.lean_rad)) == pytest.approx(0.1815283410024887, rel=1e-12)
    assert float(np.sqrt(np.mean(ride.lean_rad**2))) == pytest.approx(0.04585455631528965,
                                                                      rel=1e-12)
    np.testing.assert_array_equal(ride.true_class, [-1] * 5 + [1] * 35 + [3] * 43 + [-1] * 4)
