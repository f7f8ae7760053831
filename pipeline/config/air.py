"""The scenario's air mass in the map's own axes: the wind as the planner, the checker and the controllers see it.

A geo-referenced map's grid is turned against true north by its meridian convergence
(:class:`planners.geoframe.GridFrame`); a wind given by where it blows from, clockwise from true north,
is turned into the grid's axes at the map's centre. Without geo-reference the axes are true east and north.
Imports the configuration's foundation and ``planners`` only, so planning, checking and flying share it.
"""

from __future__ import annotations

from aircraft.plant import Wind
from flightworthy.protocols import Terrain
from pipeline.config.scenario import Scenario
from pipeline.errors import ConfigError
from planners.geoframe import GridFrame


def map_frame(terrain: Terrain, *, source: str | None = None) -> GridFrame | None:
    """The geo-referenced terrain's :class:`planners.geoframe.GridFrame` (None without geo-reference);
    a ConfigError naming ``[terrain] file`` when its CRS needs pyproj and pyproj is missing."""
    geo = getattr(terrain, "geo", None)
    if geo is None:
        return None
    try:
        return GridFrame(geo, terrain.x_bounds_m, terrain.y_bounds_m)
    except ValueError as error:  # a projected CRS without pyproj
        raise ConfigError(f"[terrain] file: {error}", file=source, key="terrain.file") from None


def grid_wind_mps(terrain: Terrain, wind, *, source: str | None = None) -> tuple[float, float, float]:
    """The wind (its direction from true north) in the map's axes at the map's centre: the controller's
    and the point-mass model's wind (JSBSim takes the true one). Without geo-reference the axes are true."""
    east, north = wind.east_north_mps
    frame = map_frame(terrain, source=source)
    if frame is None:
        return (east, north, 0.0)
    x, y = frame.true_to_grid(*frame.centre_m, 0.0, east, north)
    return (float(x), float(y), 0.0)


def scenario_wind_mps(scenario: Scenario) -> tuple[float, float, float] | None:
    """The scenario's steady wind in the map's axes (a batch job's scenario carries the job's wind); None in calm air."""
    wind = scenario.wind
    if wind.speed_mps == 0.0:
        return None
    return grid_wind_mps(scenario.terrain, Wind(float(wind.speed_mps), float(wind.from_rad)), source=scenario.source)
