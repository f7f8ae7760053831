"""The wind triangle: the air-relative course and climb that keep the ground velocity along a direction.

Ground velocity = air velocity + wind (Beard & McLain, *Small Unmanned Aircraft: Theory and
Practice*, Princeton UP 2012, §2.3, doi:10.1515/9781400840601). For a unit direction ``t`` (the
path's tangent), airspeed ``V`` and a steady wind ``w`` (the air-mass velocity, where it blows TO),
the ground speed along ``t`` is the positive root of ``|s t - w| = V``::

    s = t.w + sqrt((t.w)^2 - |w|^2 + V^2)

and the air velocity is ``a = s t - w``: its course ``atan2(a_y, a_x)`` (crabbed into the wind) and
its flight-path angle ``asin(a_z / V)`` (a tailwind shallows the ground gradient a climb through the
air makes, so a path's gradient needs a steeper climb through the air downwind, a shallower one upwind).

With a climb angle ``gamma`` through the air fixed (e.g. held to what the airframe can sustain), the
course alone keeps the ground track on ``t``: the air velocity's component across the track cancels
the wind's, ``V cos(gamma) sin(chi_air - chi_track) = -w_left`` (:func:`crab_course_rad`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class AirVelocity:
    """The air-relative velocity that flies along a direction: course and climb angle through the air (rad, the
    ENU conventions of :mod:`aircraft.types`), and the ground speed along the direction (m/s)."""

    course_rad: float
    flight_path_rad: float
    ground_speed_mps: float


def _unit(tangent) -> tuple[float, float, float]:
    tx, ty, tz = (float(v) for v in np.asarray(tangent, dtype=float).reshape(3))
    norm = math.sqrt(tx * tx + ty * ty + tz * tz)
    if not norm > 0.0:
        raise ValueError(f"the direction must be a non-zero vector, got {tangent!r}")
    return tx / norm, ty / norm, tz / norm


def air_velocity(tangent, airspeed_mps: float, wind_mps) -> AirVelocity | None:
    """The air velocity at ``airspeed_mps`` whose sum with ``wind_mps`` points along ``tangent``; None when no
    airspeed of that size can fly along it (the wind is stronger than the airspeed there)."""
    tx, ty, tz = _unit(tangent)
    wx, wy, wz = (float(v) for v in np.asarray(wind_mps, dtype=float).reshape(3))
    v = float(airspeed_mps)
    along = tx * wx + ty * wy + tz * wz
    discriminant = along * along - (wx * wx + wy * wy + wz * wz) + v * v
    if discriminant < 0.0:
        return None
    ground_speed = along + math.sqrt(discriminant)
    if not ground_speed > 0.0:
        return None
    ax, ay, az = ground_speed * tx - wx, ground_speed * ty - wy, ground_speed * tz - wz
    return AirVelocity(course_rad=math.atan2(ay, ax), flight_path_rad=math.asin(min(max(az / v, -1.0), 1.0)),
                       ground_speed_mps=ground_speed)


def crab_course_rad(tangent, airspeed_mps: float, flight_path_rad: float, wind_mps) -> float:
    """The air course that keeps the ground track along ``tangent``'s horizontal direction at ``flight_path_rad``
    through the air: the track's course less the wind correction angle ``asin(w_left / (V cos(gamma)))``
    (clamped to 90 deg when the crosswind exceeds the horizontal airspeed)."""
    tx, ty, _ = (float(v) for v in np.asarray(tangent, dtype=float).reshape(3))
    wx, wy = (float(v) for v in np.asarray(wind_mps, dtype=float).reshape(3)[:2])
    horizontal = math.hypot(tx, ty)
    # the wind's component to the left of the track (none for a vertical direction, which has no track)
    w_left = (-ty * wx + tx * wy) / horizontal if horizontal > 0.0 else 0.0
    horizontal_air = max(float(airspeed_mps) * math.cos(float(flight_path_rad)), 1.0)
    return math.atan2(ty, tx) - math.asin(max(-1.0, min(1.0, w_left / horizontal_air)))


def air_flight_path_rad(tangent, airspeed_mps, wind_mps, m=np):
    """The climb angle through the air that keeps the ground velocity along unit tangents (the last axis of
    ``tangent``, or CasADi vectors with ``m=casadi``), elementwise; where no airspeed of that size reaches
    along a tangent the root is taken at 0 (the nearest the aircraft can come).

    ``m`` is the math module (``numpy`` or ``casadi``: its ``sqrt``, ``fmax``, ``fmin`` and ``arcsin``/``asin``).
    """
    if m is np:
        tangent = np.asarray(tangent, dtype=float)
        tx, ty, tz = tangent[..., 0], tangent[..., 1], tangent[..., 2]
    else:
        tx, ty, tz = tangent[0], tangent[1], tangent[2]
    wx, wy, wz = wind_mps[0], wind_mps[1], wind_mps[2]
    along = tx * wx + ty * wy + tz * wz
    discriminant = along * along - (wx * wx + wy * wy + wz * wz) + airspeed_mps * airspeed_mps
    ground_speed = along + m.sqrt(m.fmax(discriminant, 0.0))
    ratio = (ground_speed * tz - wz) / airspeed_mps
    asin = np.arcsin if m is np else m.asin
    return asin(m.fmin(m.fmax(ratio, -1.0), 1.0))
