"""Vehicles that differ from the classifier's: the model mismatches of the accuracy goals.

A simulated ride (:func:`onboard.simulation.ride.simulate_ride`) may be made
with another vehicle than the one the classifier assumes; these are the
mismatches its accuracy is checked against (tests, ``bench/``).

Imports :mod:`onboard.vehicle`.
"""

from __future__ import annotations

from onboard.vehicle import Vehicle

__all__ = ["mismatched_vehicles"]


def mismatched_vehicles(vehicle: Vehicle) -> dict[str, Vehicle]:
    """The model mismatches of the accuracy goals, by name.

    Suspension stiffness and damping each +/-20 % (front and rear together),
    tyre stiffness -25 %, and an 80 kg pillion sitting 0.45 m behind the COG
    (mass, pitch inertia by the parallel-axis rule, and the COG shift).
    """
    v = vehicle
    m = v.sprung_mass_kg + 80.0
    shift = 80.0 * 0.45 / m
    return {
        "stiffness+20": v.replace(front_stiffness_npm=v.front_stiffness_npm * 1.2,
                                  rear_stiffness_npm=v.rear_stiffness_npm * 1.2),
        "stiffness-20": v.replace(front_stiffness_npm=v.front_stiffness_npm * 0.8,
                                  rear_stiffness_npm=v.rear_stiffness_npm * 0.8),
        "damping+20": v.replace(front_damping_nspm=v.front_damping_nspm * 1.2,
                                rear_damping_nspm=v.rear_damping_nspm * 1.2),
        "damping-20": v.replace(front_damping_nspm=v.front_damping_nspm * 0.8,
                                rear_damping_nspm=v.rear_damping_nspm * 0.8),
        "tyre-25": v.replace(tyre_stiffness_npm=v.tyre_stiffness_npm * 0.75,
                             front_tyre_stiffness_npm=v.k_tyre_front_npm * 0.75,
                             rear_tyre_stiffness_npm=v.k_tyre_rear_npm * 0.75),
        "pillion+80kg": v.replace(
            sprung_mass_kg=m,
            pitch_inertia_kgm2=v.pitch_inertia_kgm2 + v.sprung_mass_kg * shift**2
            + 80.0 * (0.45 - shift) ** 2,
            cog_to_front_m=v.cog_to_front_m + shift,
            cog_to_rear_m=v.cog_to_rear_m - shift),
    }
