"""Analytic test paths as dense samples ``(n, 3)``: built from a curvature and climb profile.

A path is integrated from its horizontal curvature ``kappa(s)`` and flight-path angle
``gamma(s)`` over arc length, so turns can be entered through clothoids (curvature ramps), as
an aircraft with a finite roll rate must fly them. Used by the tests and the tracking benchmarks.

``radius_m`` is ``1 / kappa`` with ``kappa`` the course's rate per metre of (3-D) arc length: at a
climb angle ``gamma`` the horizontal radius is ``radius_m * cos(gamma)`` and the 3-D curvature
``cos(gamma) / radius_m``.
"""

from __future__ import annotations

import numpy as np


def integrate_profile(s_m: np.ndarray, curvature_per_m: np.ndarray, flight_path_rad: np.ndarray, *,
                      start_m=(0.0, 0.0, 0.0), course_rad: float = 0.0) -> np.ndarray:
    """Samples of the path with the given horizontal curvature (CCW positive) and climb angle."""
    s = np.asarray(s_m, dtype=float)
    ds = np.diff(s)
    kappa = np.asarray(curvature_per_m, dtype=float)
    gamma = np.asarray(flight_path_rad, dtype=float)
    chi = course_rad + np.concatenate([[0.0], np.cumsum(0.5 * (kappa[1:] + kappa[:-1]) * ds)])
    step = np.column_stack([np.cos(gamma) * np.cos(chi), np.cos(gamma) * np.sin(chi), np.sin(gamma)])
    mid = 0.5 * (step[1:] + step[:-1]) * ds[:, None]
    return np.asarray(start_m, dtype=float) + np.vstack([np.zeros(3), np.cumsum(mid, axis=0)])


def straight_line(length_m: float, *, start_m=(0.0, 0.0, 500.0), course_rad: float = 0.0,
                  flight_path_rad: float = 0.0, samples: int = 100) -> np.ndarray:
    s = np.linspace(0.0, length_m, samples)
    return integrate_profile(s, np.zeros_like(s), np.full_like(s, flight_path_rad), start_m=start_m,
                             course_rad=course_rad)


def circle_with_entry(radius_m: float, *, turns: float = 1.0, lead_in_m: float = 300.0, ramp_m: float = 300.0,
                      start_m=(0.0, 0.0, 500.0), left: bool = True, spacing_m: float = 2.0) -> np.ndarray:
    """Straight lead-in, a clothoid ramping the curvature to ``1/radius``, then ``turns`` full circles."""
    circle_m = turns * 2.0 * np.pi * radius_m
    total = lead_in_m + ramp_m + circle_m
    s = np.linspace(0.0, total, int(total / spacing_m) + 1)
    kappa = np.clip((s - lead_in_m) / ramp_m, 0.0, 1.0) / radius_m * (1.0 if left else -1.0)
    return integrate_profile(s, kappa, np.zeros_like(s), start_m=start_m)


def s_curve_climb(radius_m: float, *, turn_rad: float = np.pi / 2, climb_rad: float = np.radians(3.0),
                  lead_in_m: float = 200.0, ramp_m: float = 250.0, start_m=(0.0, 0.0, 500.0),
                  spacing_m: float = 2.0) -> np.ndarray:
    """Lead-in, a left turn of ``turn_rad``, a right turn back, climbing at ``climb_rad`` in the middle.

    Curvature ramps over ``ramp_m`` at the ends of each turn (clothoids); the climb angle ramps in
    and out over ``ramp_m`` too, so the path stays inside a finite pitch-rate capability.
    """
    arc_m = max(turn_rad * radius_m - ramp_m, 0.0)  # constant-curvature part of each turn
    turn_len = 2.0 * ramp_m + arc_m
    total = 2.0 * lead_in_m + 2.0 * turn_len
    s = np.linspace(0.0, total, int(total / spacing_m) + 1)

    def bump(s0: float, length: float) -> np.ndarray:  # trapezoid 0 -> 1 -> 0 with ramps of ramp_m
        up = np.clip((s - s0) / ramp_m, 0.0, 1.0)
        down = np.clip((s0 + length - s) / ramp_m, 0.0, 1.0)
        return np.minimum(up, down)

    kappa = (bump(lead_in_m, turn_len) - bump(lead_in_m + turn_len, turn_len)) / radius_m
    gamma = climb_rad * bump(lead_in_m, 2.0 * turn_len)
    return integrate_profile(s, kappa, gamma, start_m=start_m)


def helix(radius_m: float, *, flight_path_rad: float, turns: float = 1.5, lead_in_m: float = 200.0,
          ramp_m: float = 250.0, start_m=(0.0, 0.0, 500.0), left: bool = True, spacing_m: float = 2.0) -> np.ndarray:
    """Lead-in, then ``turns`` full turns climbing (``flight_path_rad`` > 0) or descending, then a lead-out.

    The curvature and the climb angle ramp in together over ``ramp_m`` (a clothoid entering a
    climbing turn) and out again over ``ramp_m`` at the end; ``turns`` counts the constant part.
    """
    circle_m = turns * 2.0 * np.pi * radius_m
    total = 2.0 * lead_in_m + 2.0 * ramp_m + circle_m
    s = np.linspace(0.0, total, int(total / spacing_m) + 1)
    up = np.clip((s - lead_in_m) / ramp_m, 0.0, 1.0)
    down = np.clip((total - lead_in_m - s) / ramp_m, 0.0, 1.0)
    bump = np.minimum(up, down)
    kappa = bump / radius_m * (1.0 if left else -1.0)
    return integrate_profile(s, kappa, flight_path_rad * bump, start_m=start_m)
