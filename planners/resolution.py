"""How densely a path is sampled: by the terrain's detail and by the aircraft's turns, not by a fixed count.

Every stage reads a path as its samples, the polyline between them (docs/algorithms.md, "The
path"). Two spacings decide how many samples that takes:

* :func:`terrain_spacing_m` -- the terrain's own detail: half a DEM cell (the smaller side), or
  half the smallest attenuation of a Gaussian peak that matters (a peak whose whole height is
  below the clearance cannot make a ridge). At that spacing a sample lands on every ridge a grid
  can hold or a peak can make; the optimizers' fitness and the refinement's constraints sample at
  it. The checker needs no such density: it judges the clearance of the segments between samples
  exactly (:mod:`planners.clearance`).
* :func:`aircraft_spacing_m` -- the chord between two samples of a turn at the tightest radius ``R``
  the aircraft may fly sags ``s^2 / (8 R)`` below the arc: at ``sqrt(8 R SAG_TOLERANCE_M)`` the
  polyline is within :data:`SAG_TOLERANCE_M` of the curve the aircraft is asked to fly. The path
  written to ``path.json`` (the one the controller follows, the checker judges and the export turns
  into a mission) is sampled at it.
"""

from __future__ import annotations

import math

import numpy as np

SAG_TOLERANCE_M = 0.25
MAX_PATH_SAMPLES = 20_000  # a 200 km route at 10 m: path.json stays a few MB
MAX_FITNESS_SAMPLES = 2_000  # the optimizers' population holds (particles x samples) points per step
FITNESS_STRETCH = 1.5  # the fitness samples 1.5 x the straight distance at the terrain's spacing


def terrain_spacing_m(terrain, min_clearance_m: float = 0.0) -> float:
    """Half the terrain's finest detail (module docstring); ``inf`` for a terrain without one (flat)."""
    x_m = getattr(terrain, "x_m", None)
    if x_m is not None:
        cells = np.concatenate([np.diff(np.asarray(x_m, float)), np.diff(np.asarray(terrain.y_m, float))])
        return 0.5 * float(cells.min())
    peaks = getattr(terrain, "peaks", None)
    if peaks is None or len(peaks) == 0:
        return math.inf
    peaks = np.asarray(peaks, dtype=float)
    tall = np.abs(peaks[:, 2]) > min_clearance_m
    widths = np.minimum(peaks[:, 3], peaks[:, 4])[tall if tall.any() else slice(None)]
    return 0.5 * float(widths.min())


def aircraft_spacing_m(max_curvature_per_m: float) -> float:
    """The spacing at which a chord of the tightest turn sags :data:`SAG_TOLERANCE_M` (module docstring)."""
    if not max_curvature_per_m > 0:
        return math.inf
    return math.sqrt(8.0 * SAG_TOLERANCE_M / max_curvature_per_m)


def samples_for(length_m: float, spacing_m: float, *, minimum: int, maximum: int = MAX_PATH_SAMPLES) -> int:
    """Samples that put ``spacing_m`` or less between neighbours over ``length_m``, within [minimum, maximum]."""
    if not (math.isfinite(spacing_m) and spacing_m > 0 and math.isfinite(length_m)):
        return max(int(minimum), 3)
    return int(min(max(math.ceil(length_m / spacing_m) + 1, minimum, 3), maximum))
