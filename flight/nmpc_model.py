"""The prediction model and the stage-parameter layout that both NMPCs share (:mod:`flight.nmpc`, :mod:`flight.nmpc_rti`).

One shooting interval of the airframe's point-mass model (:func:`aircraft.point_mass.rk4_step`,
``rk4_substeps`` RK4 steps), the unit ground velocity the direction residual compares with the
path's tangent, and the number of parameters per stage.
"""

from __future__ import annotations

import math

import casadi as ca

from aircraft.point_mass import InnerLoopLags, rk4_step
from flight.nmpc_options import NMPCOptions

STAGE_PARAMS = 9  # reference point (3), tangent (3), bank feed-forward, flight-path angle, terrain height


def unit_ground_velocity(x, wind):
    """The unit ground velocity of state ``x`` (air course, flight-path angle, airspeed) in ``wind`` (CasADi)."""
    chi, gamma, speed = x[3], x[4], x[5]
    vg = ca.vertcat(speed * ca.cos(gamma) * ca.cos(chi) + wind[0],
                    speed * ca.cos(gamma) * ca.sin(chi) + wind[1],
                    speed * ca.sin(gamma) + wind[2])
    return vg / ca.sqrt(ca.sumsqr(vg) + 1e-6)


def interval(state, command, wind, lags: InnerLoopLags, o: NMPCOptions, m=math) -> list:
    """The model over one shooting interval: ``rk4_substeps`` RK4 steps of ``dt_s / rk4_substeps``."""
    h = o.dt_s / o.rk4_substeps
    for _ in range(o.rk4_substeps):
        state = rk4_step(state, command, wind, lags, h, m)
    return state
