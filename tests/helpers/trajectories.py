"""Straight level flights (with an optional climb), the flat map under them and the limits they are judged by,
for the verdict and report tests."""

from __future__ import annotations

import math

import numpy as np

from pipeline.flyability.limits import Limits
from pipeline.flyability.trajectory import Trajectory

LIMITS = Limits("aircraft", 0.01, math.radians(8.0), math.radians(8.0), 20.0)


class FlatMap:
    """Flat ground under a 1200 m x 200 m map (what the figures draw)."""

    x_bounds_m = (0.0, 1200.0)
    y_bounds_m = (-100.0, 100.0)
    max_height_m = 0.0

    def height(self, x_m, y_m):
        return np.zeros(np.broadcast(np.asarray(x_m), np.asarray(y_m)).shape)


def line(duration_s=40.0, *, climb_rate_mps=0.0, climb_window=None, altitude_m=100.0):
    t = np.arange(0.0, duration_s, 0.05)
    vz = np.zeros_like(t)
    if climb_window is not None:
        vz[(t >= climb_window[0]) & (t <= climb_window[1])] = climb_rate_mps
    z = altitude_m + np.cumsum(vz) * 0.05
    p = np.column_stack([25.0 * t, 0 * t, z])
    v = np.column_stack([np.full_like(t, 25.0), 0 * t, vz])
    return Trajectory(t, p, v, cross_track_m=0.3 * np.sin(t))
