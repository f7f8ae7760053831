"""Flight limits shared by the planner's fitness and the checker (one object feeds both)."""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class Limits:
    """Curvature, climb, descent and clearance limits in scenario units (m, rad).

    ``mode`` is ``"paper"`` (the IPSO paper's kappa_max = 0.5 and theta_max = pi/3 in scenario units,
    zero clearance) or ``"aircraft"`` (taken from an airframe's envelope, see :func:`resolve_limits`).
    """

    mode: str
    max_curvature_per_m: float
    max_climb_rad: float
    max_descent_rad: float  # magnitude, positive
    min_clearance_m: float


PAPER_LIMITS = Limits(
    mode="paper",
    max_curvature_per_m=0.5,
    max_climb_rad=math.pi / 3,
    max_descent_rad=math.pi / 3,
    min_clearance_m=0.0,
)
