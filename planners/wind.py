"""A path flown through a steady wind: the wind triangle, and the path's curvature and climb through the air.

An aircraft holds its airspeed ``V_a`` relative to the air mass; over the ground it moves with the
air velocity plus the wind ``w`` (Beard & McLain, *Small Unmanned Aircraft: Theory and Practice*,
Princeton 2012, sec. 2.3: the wind triangle). Along a ground path with unit tangent ``T`` the
ground speed ``V_g`` is the root of ``|V_g T - w| = V_a``::

    V_g = T.w + sqrt((T.w)^2 - |w|^2 + V_a^2)

The air velocity is ``v_a = V_g T - w`` (its length ``V_a``). The path is given by its derivatives
``v = dr/du``, ``a = d^2r/du^2`` with respect to any parameter ``u``; flown at ``V_g`` the ground
acceleration is ``a_g = (V_g / |v|) ((grad_T V_g . dT/du) T + V_g dT/du)`` with
``dT/du = (a - (a.T) T) / |v|`` and ``grad_T V_g = w (1 + T.w / sqrt(...))``. What the aircraft must do
is read in the air:

* the curvature of the path through the air, ``kappa_a = |v_a x a_g| / V_a^3``; in a coordinated turn
  ``g tan(bank) = kappa_a V_a^2`` (Beard & McLain sec. 9.2): into the wind a ground track curves
  tighter for the same bank, downwind it needs more bank;
* the flight-path angle through the air, ``sin(gamma_a) = v_a,z / V_a``: a tailwind shallows the
  gradient the aircraft can climb over the ground.

In calm air ``V_g = V_a``, ``kappa_a`` is the path's own curvature ``|v x a| / |v|^3`` and
``gamma_a`` its flight-path angle. The functions work coordinate by coordinate on numpy arrays or on
CasADi symbols alike (``sqrt`` is passed in), so the planners' fitness, the refinement's NLP and the
checker compute one quantity. A wind as fast as the airspeed has no triangle: ``V_g`` is then not
real (NaN in numpy).
"""

from __future__ import annotations

import numpy as np

from flightworthy.geodesy import GRAVITY_MPS2


def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def air_kinematics(v, a, wind, airspeed, *, sqrt=np.sqrt):
    """``(v_air, a_ground, V_g)`` of a path with derivatives ``v``, ``a`` (each a 3-tuple of coordinates:
    arrays of one shape, or CasADi symbols) flown at ``airspeed`` through ``wind`` (a 3-tuple, m/s)."""
    speed = sqrt(_dot(v, v))
    tangent = tuple(c / speed for c in v)
    along = _dot(a, tangent)
    d_tangent = tuple((a[i] - along * tangent[i]) / speed for i in range(3))
    t_w = _dot(tangent, wind)
    root = sqrt(t_w * t_w - _dot(wind, wind) + airspeed * airspeed)
    ground_speed = t_w + root
    gain = 1.0 + t_w / root
    d_ground_speed = gain * _dot(wind, d_tangent)  # (grad_T V_g) . dT/du
    rate = ground_speed / speed  # du/dt
    a_ground = tuple(rate * (d_ground_speed * tangent[i] + ground_speed * d_tangent[i]) for i in range(3))
    v_air = tuple(ground_speed * tangent[i] - wind[i] for i in range(3))
    return v_air, a_ground, ground_speed


def air_curvature_squared_scaled(v, a, wind, airspeed, *, sqrt=np.sqrt):
    """``|v_a x a_g|^2``: the squared air curvature times ``V_a^6`` (no division by the airspeed)."""
    v_air, a_ground, _ = air_kinematics(v, a, wind, airspeed, sqrt=sqrt)
    c = _cross(v_air, a_ground)
    return _dot(c, c)


def air_curvature_per_m(v, a, wind, airspeed: float) -> np.ndarray:
    """``kappa_a = |v_a x a_g| / V_a^3`` (1/m) on numpy arrays ``v``, ``a`` of shape (..., 3); ``wind`` (3,)."""
    v, a = np.asarray(v, float), np.asarray(a, float)
    components = air_curvature_squared_scaled(np.moveaxis(v, -1, 0), np.moveaxis(a, -1, 0), tuple(np.asarray(wind, float)), airspeed)
    return np.sqrt(components) / airspeed**3


def air_climb_rad(v, wind, airspeed: float) -> np.ndarray:
    """The flight-path angle through the air ``asin(v_a,z / V_a)`` of a path with tangents ``v`` (..., 3)."""
    v = np.moveaxis(np.asarray(v, float), -1, 0)
    zero = np.zeros_like(v[0])
    v_air, _, _ = air_kinematics(v, (zero, zero, zero), tuple(np.asarray(wind, float)), airspeed)
    return np.arcsin(np.clip(v_air[2] / airspeed, -1.0, 1.0))


def ground_speed_mps(v, wind, airspeed: float) -> np.ndarray:
    """``V_g`` along tangents ``v`` (..., 3) through ``wind`` (3,) at ``airspeed``."""
    v = np.moveaxis(np.asarray(v, float), -1, 0)
    zero = np.zeros_like(v[0])
    _, _, ground = air_kinematics(v, (zero, zero, zero), tuple(np.asarray(wind, float)), airspeed)
    return ground


def bank_for_curvature_rad(curvature_per_m, airspeed_mps, g_mps2: float = GRAVITY_MPS2):
    """The bank of a coordinated turn of air curvature ``kappa_a`` at ``V_a``: ``atan(kappa_a V_a^2 / g)``."""
    return np.arctan(np.asarray(curvature_per_m, float) * np.asarray(airspeed_mps, float) ** 2 / g_mps2)

