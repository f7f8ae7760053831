"""The wind triangle: a velocity through a steady wind, the one definition every package uses.

An aircraft holds its airspeed ``V_a`` relative to the air mass; over the ground it moves with the
air velocity plus the wind ``w`` (the air mass's velocity, where it blows TO; Beard & McLain, *Small
Unmanned Aircraft: Theory and Practice*, Princeton 2012, sec. 2.3, doi:10.1515/9781400840601). Along a
ground direction with unit tangent ``T`` the ground speed ``V_g`` is the positive root of
``|V_g T - w| = V_a``::

    V_g = T.w + sqrt((T.w)^2 - |w|^2 + V_a^2)

and the air velocity is ``v_a = V_g T - w``: its course is the track's crabbed into the wind, its
flight-path angle ``asin(v_a,z / V_a)`` the climb through the air that the direction's gradient over the
ground needs (steeper downwind, shallower upwind). :func:`along_track` computes it coordinate by
coordinate on floats, numpy arrays or CasADi symbols alike (``sqrt`` is passed in): the planners'
curvature and climb through the air (``planners.wind``), the flight's start and the controllers'
climb feed-forward compute one triangle.

With a climb angle ``gamma`` through the air held (e.g. to what the airframe sustains) the course alone
keeps the ground track on ``T``: the air velocity's component across the track cancels the wind's,
``V_a cos(gamma) sin(chi_air - chi_track) = -w_left`` (:func:`crab_course_rad`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


def along_track(tangent, wind, airspeed, *, sqrt=np.sqrt):
    """``(T.w, root, V_g, v_air)`` along the unit ``tangent`` (a 3-tuple of coordinates: floats, arrays of one
    shape or CasADi symbols) through ``wind`` (a 3-tuple, m/s) at ``airspeed``: the wind along the track, the
    triangle's square root, the ground speed and the air velocity (a 3-tuple). A wind as fast as the
    airspeed across the track has no triangle: the root is then not real (NaN with numpy's ``sqrt``)."""
    t_w = tangent[0] * wind[0] + tangent[1] * wind[1] + tangent[2] * wind[2]
    root = sqrt(t_w * t_w - (wind[0] * wind[0] + wind[1] * wind[1] + wind[2] * wind[2]) + airspeed * airspeed)
    ground_speed = t_w + root
    v_air = tuple(ground_speed * tangent[i] - wind[i] for i in range(3))
    return t_w, root, ground_speed, v_air


@dataclass(frozen=True)
class AirVelocity:
    """The air-relative velocity that flies along a direction: its course and climb angle through the air (rad;
    the ENU conventions of :mod:`aircraft.types`) and the ground speed along the direction (m/s)."""

    course_rad: float
    flight_path_rad: float
    ground_speed_mps: float


def air_velocity(tangent, airspeed_mps: float, wind_mps) -> AirVelocity | None:
    """The air velocity at ``airspeed_mps`` whose sum with ``wind_mps`` points along ``tangent`` (any non-zero
    length); None when no airspeed of that size flies along it (the wind is too strong there)."""
    t = np.asarray(tangent, dtype=float).reshape(3)
    norm = float(np.linalg.norm(t))
    if not norm > 0.0:
        raise ValueError(f"the direction must be a non-zero vector, got {tangent!r}")
    unit = tuple(float(c) / norm for c in t)
    wind = tuple(float(w) for w in np.asarray(wind_mps, dtype=float).reshape(3))
    v = float(airspeed_mps)
    _, root, ground_speed, (ax, ay, az) = along_track(unit, wind, v, sqrt=lambda x: math.sqrt(x) if x >= 0.0 else math.nan)
    if not ground_speed > 0.0:  # NaN too: no triangle
        return None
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
    """The climb through the air that keeps the ground velocity along unit tangents (the last axis of an array,
    or a CasADi vector with ``m=casadi``), elementwise; where no triangle exists the root is taken at 0 (the
    nearest the aircraft comes), so the result is always finite.

    ``m`` is the math module: ``numpy`` or ``casadi`` (its ``sqrt``, ``fmax``, ``fmin``, ``arcsin``/``asin``).
    """
    if m is np:
        tangent = np.asarray(tangent, dtype=float)
        coordinates = (tangent[..., 0], tangent[..., 1], tangent[..., 2])
    else:
        coordinates = (tangent[0], tangent[1], tangent[2])
    wind = (wind_mps[0], wind_mps[1], wind_mps[2])
    _, _, _, v_air = along_track(coordinates, wind, airspeed_mps, sqrt=lambda x: m.sqrt(m.fmax(x, 0.0)))
    asin = np.arcsin if m is np else m.asin
    return asin(m.fmin(m.fmax(v_air[2] / airspeed_mps, -1.0), 1.0))
