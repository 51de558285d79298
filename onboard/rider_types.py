"""The rider types of thesis Table 4.5 (Section 4.2.4), defined once for every package.

A rider type is a lateral acceleration threshold ``g_th`` in g (the curve
speed ``v_max,c = sqrt(g_th g / c)`` of Eq. 4.12) and a maximum speed
``v(r)`` in m/s per ISO 8608 road class. The thesis' table gives A..E::

    beginner  g_th 0.36   36 28 17  8  5
    advanced  g_th 0.68   48 39 23 14  8
    expert    g_th 1.00   60 50 30 20 10

It is here, in the base layer, because two packages that may not import each
other read it: :mod:`replay.riders` builds its built-in riders from it (F..H
take the speed of E there), and :mod:`fleet.population.personas` lets a
persona name one (``rider = "beginner"``; F..H have no cap there, as the
table gives none).

No imports from the tree: cheap to load from any layer.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["TABLE_4_5", "TABLE_4_5_CLASSES", "RiderType"]

#: The road classes Table 4.5 gives a speed for, in order.
TABLE_4_5_CLASSES: tuple[str, ...] = ("A", "B", "C", "D", "E")


@dataclass(frozen=True)
class RiderType:
    """One row of thesis Table 4.5.

    Attributes
    ----------
    name:
        ``beginner``, ``advanced`` or ``expert``.
    lateral_g:
        ``g_th`` in g (Eq. 4.12).
    max_speed_mps:
        ``v(r)`` in m/s for the classes of :data:`TABLE_4_5_CLASSES` (A..E), in order.
    """

    name: str
    lateral_g: float
    max_speed_mps: tuple[float, ...]

    def speed_by_class_mps(self) -> dict[str, float]:
        """``v(r)`` in m/s by class letter, A..E."""
        return dict(zip(TABLE_4_5_CLASSES, self.max_speed_mps, strict=True))


#: Thesis Table 4.5, by name, in the table's order.
TABLE_4_5: dict[str, RiderType] = {
    r.name: r for r in (
        RiderType("beginner", 0.36, (36.0, 28.0, 17.0, 8.0, 5.0)),
        RiderType("advanced", 0.68, (48.0, 39.0, 23.0, 14.0, 8.0)),
        RiderType("expert", 1.00, (60.0, 50.0, 30.0, 20.0, 10.0)),
    )
}
