"""Quasi-steady cornering on top of the in-plane half-vehicle.

The thesis' lateral damage matrix (Section 5.4, Table 5.3) came out
implausible because an MBS rider controller had to find the steering that
keeps the bike on the trajectory, and sometimes steered wildly. The
built-in model has no controller to misbehave: the rider holds exactly the
lean the trajectory needs, and the vertical dynamics of the half-vehicle
ride on top of it.

The model, per instant (``a_y = v^2 c``, ``c`` the path curvature at the
centre of gravity, positive to the right):

- **Load angle.** In a quasi-steady turn the resultant of gravity and the
  centripetal acceleration acts in the plane through the contact line and
  the CoG, at ``phi_i = atan(a_y / g)`` from the vertical (thesis Eq. 5.5:
  ``a_y = v^2 c``). The rider's roll angle ``phi`` equals ``phi_i`` for
  zero-width tyres; with the vehicle's ``tyre_crown_radius_m`` it is
  ``phi = phi_i + arcsin(t sin(phi_i) / (h - t))``
  (:func:`onboard.curves.roll_angle_rad`), which is what the onboard curve
  detector inverts, so a simulated ride reads back with its curvature.
- **The half-vehicle in the load plane.** The in-plane model of
  :mod:`replay.loads.model` stands in that plane, where gravity is
  ``g n`` with the load factor ``n = 1 / cos(phi_i) = sqrt(1 + (a_y/g)^2)``:
  suspension and tyres carry ``n`` times their straight-line loads (1.41 at
  1 g) and the body sinks accordingly.
- **Roughness keeps acting.** A tyre leaning at ``phi_i`` is pressed into a
  road that rises by ``dz`` along its own plane by ``dz / cos(phi_i)`` (a
  disc on a plane; the bike does not move sideways off its trajectory).
  That projection applies to the road's roughness, its content above about
  0.5 Hz at the ride's speed (the road minus its centred moving average over
  :data:`HIGHPASS_S`): the slow part (the road's mean level, long
  undulations) is followed by the trajectory and not projected, so a change
  of lean on a road that sits a few centimetres above where the ride began
  does not push the bike.
- **Tyre forces from the lean.** Each tyre's in-plane force ``F`` splits
  into the ground-frame loads ``F_z = F cos(phi_i)`` and ``F_y = F sin(phi_i)``
  (``fy_*_n``, positive to the right): in steady state ``F_y = F_z a_y / g``
  at each wheel and ``F_y,front + F_y,rear = m a_y``; roughness modulates
  both, as it does the friction a real tyre must find.

What it leaves out, and why that is acceptable for damage ranking:

- roll dynamics: the lean follows the curvature instantly (no roll inertia
  or roll rate; the thesis' standard manoeuvre changes curvature over 1 s);
- gyroscopic moments of the wheels and the engine, and all steering
  dynamics (steering angle, trail, steering torque, weave and wobble): no
  rider controller is needed because the trajectory is imposed;
- tyre relaxation: lateral force follows the vertical load without the
  delay of a relaxation length (about 0.1 s at 5 m/s, less above);
- the split into camber thrust and slip force, tyre lateral flexibility and
  the contact point moving around the crown: only the resultant is modelled,
  and the plane of the model is the load plane ``phi_i`` even where a wide
  tyre makes the wheel plane lean a few degrees more;
- yaw inertia while the curvature changes: the front/rear split of ``F_y``
  follows the vertical loads. At 20 m/s entering a 1 g curve in 1 s the yaw
  acceleration of about 0.5 rad/s^2 needs some 25 N m, 20 N at each tyre
  against about 2,500 N of lateral force;
- aerodynamic side forces and the rider's movement (hanging off);
- speed changes in the curve come from the speed profile as on the straight
  (longitudinal load transfer), without a friction limit or the combination
  of the two in a friction circle.

Pure functions over numpy arrays; imports numpy and :mod:`onboard.curves`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from onboard.constants import G_MPS2
from onboard.curves import roll_angle_rad

__all__ = ["G_MPS2", "HIGHPASS_S", "CorneringState", "cornering_state", "project_road"]

#: Window of the centred moving average whose residue (the roughness) is projected
#: onto the load plane: 2 s passes everything above 0.5 Hz (the body modes sit at
#: 1.5-2 Hz, wheel hop above 10 Hz) and keeps a road's level out of the projection.
HIGHPASS_S = 2.0


@dataclass(frozen=True)
class CorneringState:
    """The quasi-steady cornering state at each instant.

    ``tan_load_angle``: ``a_y / g = v^2 c / g`` (signed, positive to the
    right); ``load_factor``: ``n = sqrt(1 + (a_y/g)^2) = 1 / cos(phi_i)``;
    ``lean_rad``: the rider's roll angle ``phi`` in rad (``phi_i`` with the
    tyre-width correction).
    """

    tan_load_angle: np.ndarray
    load_factor: np.ndarray
    lean_rad: np.ndarray

    @property
    def straight(self) -> bool:
        """True where nothing leans: the straight-line model, bit for bit."""
        return not np.any(self.tan_load_angle)


def cornering_state(speed_mps: np.ndarray, curvature_1pm: np.ndarray, *,
                    tyre_crown_radius_m: float = 0.0,
                    cog_height_m: float = 0.0) -> CorneringState:
    """Load angle, load factor and roll angle of a quasi-steady turn.

    ``speed_mps`` (m/s) and ``curvature_1pm`` (1/m, positive right) at the
    same instants; the tyre-width parameters (m) are the vehicle file's
    (``tyre_crown_radius_m = 0``: zero-width tyres, ``phi = phi_i``).
    """
    v = np.asarray(speed_mps, dtype=np.float64)
    c = np.asarray(curvature_1pm, dtype=np.float64)
    tan_i = v * v * c / G_MPS2
    lean = roll_angle_rad(np.arctan(tan_i), tyre_crown_radius_m, cog_height_m)
    return CorneringState(tan_load_angle=tan_i, load_factor=np.sqrt(1.0 + tan_i * tan_i),
                          lean_rad=lean)


def _centred_mean(x: np.ndarray, half_width: int) -> np.ndarray:
    """Mean of ``x`` over ``[i - half_width, i + half_width]``, the window cut at the ends."""
    csum = np.concatenate([[0.0], np.cumsum(x)])
    i = np.arange(x.size)
    lo = np.maximum(i - half_width, 0)
    hi = np.minimum(i + half_width + 1, x.size)
    return (csum[hi] - csum[lo]) / (hi - lo)


def project_road(z_m: np.ndarray, dz_mps: np.ndarray, load_factor: np.ndarray,
                 dt_s: float) -> tuple[np.ndarray, np.ndarray]:
    """A tyre's road input (height in m, its rate in m/s, uniform in time with step
    ``dt_s``) as the model in the load plane feels it.

    The roughness, ``r = z - mean_2s(z)``, is stretched by the load factor
    ``n``: ``z_p = z + (n - 1) r`` and ``dz_p = dz + (n - 1)(dz - dmean) + n' r``
    (``n'`` and ``dmean`` by central differences). Where ``n = 1`` the input is
    returned unchanged.
    """
    z = np.asarray(z_m, dtype=np.float64)
    dz = np.asarray(dz_mps, dtype=np.float64)
    n = np.asarray(load_factor, dtype=np.float64)
    if not np.any(n != 1.0) or z.size < 2:
        return z, dz
    mean = _centred_mean(z, max(1, round(0.5 * HIGHPASS_S / dt_s)))
    rough = z - mean
    extra = n - 1.0
    return (z + extra * rough,
            dz + extra * (dz - np.gradient(mean, dt_s)) + np.gradient(n, dt_s) * rough)
