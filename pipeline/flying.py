"""Flying a scenario's path: plant, controller, reference and wind wired together; the flight files.

* :func:`fly_scenario` -- build the plant (JSBSim or the point-mass model), the controller
  (registry ``nmpc`` / ``l1`` or ``"package.module:Name"``), the arc-length reference of the
  path samples, wind and turbulence from the scenario (or overrides), and fly.
* :func:`write_flight_outputs` -- ``flight.csv`` (docs/report-schema.md), ``tracking.json`` and ``flight.png``.

A user controller named ``"package.module:Name"`` is constructed as
``Name(envelope=..., lags=..., options=..., wind_mps=..., terrain=...)`` and must offer
``reset(reference, state0)`` and ``step(state) -> (Command, ControllerStats)`` (flight.controller).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from aircraft.airframe import load_airframe
from aircraft.plant import TURBULENCE_LEVELS, Wind
from aircraft.point_mass import PointMassPlant, lags_of
from aircraft.types import InitialCondition
from flight import codegen
from flight.closed_loop import check_rates, fly, initial_condition
from flight.log import FlightLog, flight_csv_text, tracking_summary
from flight.nearest import LIBRARY as NEAREST_LIBRARY
from flight.reference import distinct_samples, reference_from_samples
from flightworthy.arrays import readonly
from flightworthy.geodesy import DEFAULT_LON_LAT_DEG
from flightworthy.plugins import PluginError, is_plugin, load_plugin
from flightworthy.protocols import Terrain
from flightworthy.settings import SettingsError
from pipeline import interrupt
from pipeline.config.air import grid_wind_mps, map_frame
from pipeline.config.scenario import Scenario, options_error, with_aircraft
from pipeline.errors import ConfigError
from pipeline.flyability.termination import LogRecord, goal_radius_m, log_record
from pipeline.io import json_safe, write_json_atomic, write_text_atomic
from pipeline.progress import compile_phase
from pipeline.registry import CONTROLLERS, PLANTS, unknown_name
from planners.georef import metres_per_degree

TRACKING_SCHEMA_VERSION = 1
PATH_END_TOLERANCE_M = 0.01  # a path's ends are the scenario's start and goal, to rounding


@dataclass(frozen=True)
class FlightResult:
    """One flight of a scenario: its log, tracking summary and the settings it was flown with."""

    scenario: str
    aircraft: str
    controller: str
    plant: str
    seed: int
    wind_speed_mps: float
    wind_from_rad: float
    turbulence: str
    path_samples_m: np.ndarray
    log: FlightLog
    tracking: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "path_samples_m", readonly(self.path_samples_m))

    def to_dict(self) -> dict[str, Any]:
        """``tracking.json``: the tracking summary and the settings the flight was flown with, JSON-safe
        (the flight's samples are ``flight.csv``, :func:`write_flight_csv`)."""
        return json_safe(dict(self.tracking))

    def settings(self) -> dict:
        return {
            "scenario": self.scenario, "aircraft": self.aircraft, "controller": self.controller, "plant": self.plant,
            "seed": self.seed, "wind_speed_mps": self.wind_speed_mps,
            "wind_from_deg": math.degrees(self.wind_from_rad) % 360.0, "turbulence": self.turbulence,
        }


def check_path_belongs(planned, scenario: Scenario, file: str) -> None:
    """ConfigError unless the planned path (a ``path.json`` read back) belongs to ``scenario``: planned
    for the scenario of that name, starting at its start, ending at its goal, waypoints inside its map.

    The ends may differ by :data:`PATH_END_TOLERANCE_M` plus a millionth of the map's diagonal
    (``path.json`` stores floats as JSON, the DEM's origin is rounded to millimetres).
    """
    where = f"{scenario.name} ({scenario.source})"
    if planned.scenario is not None and planned.scenario != scenario.name:
        raise ConfigError(f"the path was planned for scenario '{planned.scenario}', not for {where}", file=file, key="scenario")
    (x0, x1), (y0, y1) = scenario.terrain.x_bounds_m, scenario.terrain.y_bounds_m
    tolerance_m = PATH_END_TOLERANCE_M + 1e-6 * math.hypot(x1 - x0, y1 - y0)
    for key, point, expected in (("start", planned.samples_m[0], scenario.start_m), ("goal", planned.samples_m[-1], scenario.goal_m)):
        off_m = math.dist(point, expected)
        if off_m > tolerance_m:
            shown = ", ".join(f"{v:g}" for v in point)
            raise ConfigError(f"samples_m: the path's {key} ({shown}) is {off_m:.1f} m from the {key} of {where} "
                              f"({', '.join(f'{v:g}' for v in expected)}): it was planned for another scenario", file=file, key="samples_m")
    xy = planned.waypoints_m[:, :2]
    outside = np.flatnonzero((xy[:, 0] < x0 - tolerance_m) | (xy[:, 0] > x1 + tolerance_m)
                             | (xy[:, 1] < y0 - tolerance_m) | (xy[:, 1] > y1 + tolerance_m))
    if outside.size:
        x, y = xy[outside[0]]
        raise ConfigError(f"waypoints_m: waypoint {int(outside[0])} at ({x:g}, {y:g}) is outside the map of {where} "
                          f"(x in [{x0:g}, {x1:g}] m, y in [{y0:g}, {y1:g}] m): it was planned for another map",
                          file=file, key="waypoints_m")


def make_controller(name: str, *, envelope, lags, options: Mapping, wind_mps, terrain: Terrain, source: str | None = None,
                    envelope_table=None):
    """A controller from the registry or a ``"package.module:Name"`` string; ConfigError if unknown or bad options.

    Registered controllers also get the airframe's ``envelope_table`` (their commands respect the
    envelope at the altitude they fly); plug-ins are built with their documented arguments.
    """
    extra = {}
    if name in CONTROLLERS:
        factory = CONTROLLERS[name]
        extra = {"envelope_table": envelope_table}
    elif is_plugin(name):
        try:
            factory = load_plugin(name, kind="controller")
        except PluginError as error:
            raise ConfigError(f"[controller] name: {error}", file=source, key="controller.name") from None
    else:
        raise ConfigError(f"[controller] name: {unknown_name('controller', name, CONTROLLERS, plugins=True)}",
                          file=source, key="controller.name")
    try:
        return factory(envelope=envelope, lags=lags, options=dict(options), wind_mps=wind_mps, terrain=terrain, **extra)
    except SettingsError as error:
        raise options_error(error, source or "scenario", "controller") from None
    except ValueError as error:
        raise ConfigError(f"[controller] options: {error}", file=source, key="controller.options") from None


def start_condition(reference, table, wind_mps) -> InitialCondition:
    """Trimmed on the path's start at the flight speed there through the air mass (``wind_mps``: the
    wind in the map's axes, as the controller knows it), crabbed into the wind, climbing through the
    air at the angle the path's start needs, no steeper than the aircraft can sustain at that altitude
    (a plan that starts steeper is then followed as well as it can be)."""
    here = table.at(float(reference.at(0.0).position_m[2]))
    return initial_condition(reference, here.cruise_speed_mps, wind_mps, max_climb_rad=here.max_climb_rad,
                             max_descent_rad=here.max_descent_rad)


def flight_limits(scenario: Scenario, cruise_speed_mps: float, path_length_m: float) -> tuple[float, float]:
    """Goal radius (:func:`pipeline.flyability.termination.goal_radius_m`, from the planned path's
    length) and time-out: the scenario's, or automatic when 0 (see the scenario schema)."""
    radius = goal_radius_m(scenario, cruise_speed_mps=cruise_speed_mps, length_m=path_length_m)
    max_time = scenario.flight.max_time_s or 2.0 * path_length_m / cruise_speed_mps + 60.0
    return float(radius), float(max_time)


def _reference(path_samples_m, path_source: str | None):
    """The arc-length reference of the path; a ConfigError naming the path when it is degenerate."""
    try:
        return reference_from_samples(path_samples_m)
    except ValueError as error:  # repeated samples only, a non-finite or malformed array
        raise ConfigError(f"the path cannot be flown: {error}", file=path_source or "the path to fly",
                          key="samples_m") from None


def _plant_dt_s(scenario: Scenario, plant: str, aircraft_name: str) -> float:
    """The plant's step: the scenario's ``[flight] plant_rate_hz``, else the airframe's (JSBSim) or 120 Hz."""
    if scenario.flight.plant_rate_hz:
        return 1.0 / scenario.flight.plant_rate_hz
    if plant == "jsbsim":
        from aircraft.jsbsim_plant import plant_rate_hz  # noqa: PLC0415 (JSBSim only when flying it)

        return 1.0 / plant_rate_hz(aircraft_name)
    return 1.0 / 120.0


def check_controller_rate(scenario: Scenario, *, aircraft: str | None = None, plant: str = "jsbsim") -> float:
    """The plant's step (s) after checking the controller rate against it: a ConfigError naming
    ``[controller] rate_hz``. ``fly`` calls it before planning, the flight before the controller is
    built (an NMPC may compile its QP first)."""
    dt_s = _plant_dt_s(scenario, plant, aircraft or scenario.aircraft.name)
    try:
        check_rates(scenario.controller.rate_hz, dt_s)
    except ValueError as error:
        raise ConfigError(f"[controller] rate_hz: {error}", file=scenario.source, key="controller.rate_hz") from None
    return dt_s


def fly_scenario(scenario: Scenario, path_samples_m, *, aircraft: str | None = None, controller: str | None = None,
                 wind: tuple[float, float] | None = None, turbulence: str | None = None, seed: int,
                 plant: str = "jsbsim", callback=None, path_source: str | None = None,
                 on_compile: Callable[[str | None], None] | None = None) -> FlightResult:
    """Fly ``path_samples_m`` (n, 3) over ``scenario``'s terrain.

    ``wind`` is ``(speed_mps, from_rad)`` (meteorological: where it blows FROM, clockwise from
    north); ``aircraft``, ``controller``, ``wind`` and ``turbulence`` override the scenario's.
    ``path_source`` names the path's file in errors (a degenerate path is a ConfigError).
    ``on_compile(phase)`` hears when the flight's C code starts compiling (or waiting for another
    process compiling it): :func:`pipeline.progress.compile_phase`, e.g. "compiling the NMPC for
    c172p (once per machine)"; and ``on_compile(None)`` when that is done.
    """
    if on_compile is None:
        return _fly_scenario(scenario, path_samples_m, aircraft=aircraft, controller=controller, wind=wind,
                             turbulence=turbulence, seed=seed, plant=plant, callback=callback, path_source=path_source)
    with codegen.observed(_compile_observer(on_compile, aircraft or scenario.aircraft.name)):
        return _fly_scenario(scenario, path_samples_m, aircraft=aircraft, controller=controller, wind=wind,
                             turbulence=turbulence, seed=seed, plant=plant, callback=callback, path_source=path_source)


def _compile_observer(on_compile: Callable[[str | None], None], aircraft_name: str) -> Callable:
    """A :func:`flight.codegen.observed` observer saying what compiles, in the flight's terms."""
    def observe(event) -> None:
        what = "the path search's C code" if event.name == NEAREST_LIBRARY else f"the NMPC for {aircraft_name}"
        if event.kind in (codegen.COMPILING, codegen.WAITING):
            on_compile(compile_phase(what, waiting=event.kind == codegen.WAITING))
        elif event.kind in (codegen.COMPILED, codegen.WAITED):
            on_compile(None)

    return observe


def _fly_scenario(scenario, path_samples_m, *, aircraft, controller, wind, turbulence, seed, plant, callback,
                  path_source) -> FlightResult:
    aircraft_name = aircraft or scenario.aircraft.name
    scenario = with_aircraft(scenario, aircraft_name)  # its ceiling, and the ends checked against it
    try:
        airframe = load_airframe(aircraft_name)
    except ValueError as error:  # an unknown airframe, or a malformed airframe file
        raise ConfigError(f"[aircraft] name: {error}", file=scenario.source, key="aircraft.name") from None
    envelope, lags = airframe.envelope, lags_of(airframe)
    speed_mps, from_rad = wind if wind is not None else (scenario.wind.speed_mps, scenario.wind.from_rad)
    turbulence = turbulence or scenario.wind.turbulence
    if turbulence not in TURBULENCE_LEVELS:
        raise ConfigError(f"turbulence must be one of {', '.join(TURBULENCE_LEVELS)}, got {turbulence!r}",
                          file=scenario.source, key="wind.turbulence")
    if plant not in PLANTS:
        raise ConfigError(f"plant must be one of {', '.join(PLANTS)}, got {plant!r}")
    terrain = scenario.terrain
    wind_mps = grid_wind_mps(terrain, Wind(float(speed_mps), float(from_rad)), source=scenario.source)
    reference = _reference(path_samples_m, path_source)
    rate_hz = scenario.controller.rate_hz
    dt_s = check_controller_rate(scenario, aircraft=aircraft_name, plant=plant)  # before the controller is built
    controller_name = controller or scenario.controller.name
    options = scenario.controller.options if controller_name == scenario.controller.name else {}
    control = make_controller(controller_name, envelope=envelope, lags=lags, options=options, wind_mps=wind_mps,
                              terrain=terrain, source=scenario.source, envelope_table=airframe.envelope_table)
    if plant == "jsbsim":
        from aircraft.jsbsim_plant import JSBSimPlant  # noqa: PLC0415 (JSBSim only when flying it)

        frame, where = plant_reference(terrain, source=scenario.source)
        sim = JSBSimPlant(airframe, terrain, wind=Wind(float(speed_mps), float(from_rad)), turbulence=turbulence,
                          dt_s=dt_s, reference=frame)
    else:  # the point-mass model flies in the map's axes: the wind as the grid sees it
        sim = PointMassPlant.from_airframe(airframe, wind_mps=wind_mps, terrain=terrain, dt_s=dt_s)
        where = {}
    radius_m, max_time_s = flight_limits(scenario, envelope.cruise_speed_mps, reference.length_m)

    def step(state, command, stats) -> None:
        interrupt.check()  # a Ctrl-C the controller's solver swallowed stops the flight at the next step
        if callback is not None:
            callback(state, command, stats)

    try:
        log = fly(sim, control, reference, initial=start_condition(reference, airframe.envelope_table, wind_mps),
                  seed=int(seed), controller_rate_hz=rate_hz, goal_radius_m=radius_m, max_time_s=max_time_s,
                  terrain=terrain, callback=step)
    finally:
        sim.close()
    interrupt.check()
    outcome = FlightResult(
        scenario=scenario.name, aircraft=aircraft_name, controller=controller_name, plant=plant, seed=int(seed),
        wind_speed_mps=float(speed_mps), wind_from_rad=float(from_rad), turbulence=turbulence,
        path_samples_m=np.asarray(path_samples_m, dtype=float), log=log, tracking={},
    )
    merged = len(path_samples_m) - len(distinct_samples(path_samples_m))  # repeated samples, flown as one
    record = log_record(log.columns, log.goal_radius_m)  # the log's first line says the same: they belong together
    return dataclasses.replace(outcome, tracking={**tracking_summary(log), **outcome.settings(), "path_samples_merged": merged,
                                                  **where, "run_id": record.run_id, "log_rows": record.rows,
                                                  "schema_version": TRACKING_SCHEMA_VERSION})


def plant_reference(terrain: Terrain, *, source: str | None = None):
    """The frame JSBSim flies the map in, and what the report says of it (flat ``jsbsim_*`` and
    ``grid_*`` keys, so that the report's tracking table shows them).

    A geo-referenced terrain: :class:`planners.geoframe.GridFrame`, the terrain's own conversion
    (pyproj for a projected CRS) with the grid convergence and scale for velocities, headings and
    the wind; ``jsbsim_reference_offset_max_m`` is how far, over the map's corners and edge
    midpoints, JSBSim's latitude/longitude of a map point is from where the exports put it (the same
    conversion: zero to rounding). Without geo-reference: a tangent plane at JSBSim's default point
    (docs/geo.md, "JSBSim at the true place").
    """
    from aircraft.jsbsim_adapter import GeodeticReference  # noqa: PLC0415 (the JSBSim adapter only when flying)

    geo = getattr(terrain, "geo", None)
    if geo is None:
        lon_deg, lat_deg = DEFAULT_LON_LAT_DEG  # the point exports and ULog readers use for such a terrain too
        default = GeodeticReference(lat_deg=lat_deg, lon_deg=lon_deg, alt_m=0.0)
        return default, {"jsbsim_reference_lat_deg": default.lat_deg, "jsbsim_reference_lon_deg": default.lon_deg,
                         "jsbsim_reference": "default: the terrain has no geo-reference, JSBSim flies at its default point"}
    frame = map_frame(terrain, source=source)
    offset_m = _frame_offset_max_m(terrain, geo, frame)
    crs = geo.crs if len(geo.crs) < 80 else "its CRS (WKT in the settings)"
    return frame, {"jsbsim_reference_lat_deg": frame.lat_deg, "jsbsim_reference_lon_deg": frame.lon_deg,
                   "jsbsim_reference": f"the terrain's geo-reference, {crs}", "jsbsim_reference_offset_max_m": offset_m,
                   **frame.describe()}


def _frame_offset_max_m(terrain: Terrain, geo, frame) -> float:
    """The largest distance (m), over the map's corners and edge midpoints, between a map point's
    latitude/longitude as the exports give it and as JSBSim's frame gives it."""
    (x0, x1), (y0, y1) = terrain.x_bounds_m, terrain.y_bounds_m
    xs = np.array([x0, x1, x0, x1, 0.5 * (x0 + x1), 0.5 * (x0 + x1), x0, x1])
    ys = np.array([y0, y0, y1, y1, y0, y1, 0.5 * (y0 + y1), 0.5 * (y0 + y1)])
    lon, lat = geo.enu_to_lonlat(xs, ys)
    worst = 0.0
    for x, y, lo, la in zip(xs, ys, lon, lat):
        flown_lat, flown_lon, _ = frame.enu_to_geodetic(float(x), float(y), 0.0)
        east_m, north_m = metres_per_degree(float(la))
        worst = max(worst, math.hypot((flown_lon - lo) * east_m, (flown_lat - la) * north_m))
    return worst


def write_flight_csv(path: str | Path, log: FlightLog, tracking: Mapping | None = None) -> Path:
    """``flight.csv``: the log's record (run id, rows, goal radius: :mod:`pipeline.flyability.termination`),
    the header, then one row per logged step (columns: :data:`flight.log.FLIGHT_COLUMNS`).

    The run id and row count are ``tracking``'s when it has them (the flight's summary), else computed."""
    tracking = tracking or {}
    if "run_id" in tracking and "log_rows" in tracking:
        record = LogRecord(str(tracking["run_id"]), int(tracking["log_rows"]), float(log.goal_radius_m))
    else:
        record = log_record(log.columns, log.goal_radius_m)
    return write_text_atomic(path, flight_csv_text(log, record.line()))


def write_flight_outputs(directory: str | Path, outcome: FlightResult, *, terrain: Terrain | None = None, plot: bool = True) -> dict:
    """Write ``flight.csv``, ``tracking.json`` and (with ``terrain``) ``flight.png``; returns their paths."""
    directory = Path(directory)
    files = {
        "flight.csv": write_flight_csv(directory / "flight.csv", outcome.log, outcome.tracking),
        "tracking.json": write_json_atomic(directory / "tracking.json", outcome.to_dict()),
    }
    if plot and terrain is not None:
        from pipeline.plots.flight import write_flight_png  # noqa: PLC0415 (matplotlib only when drawing)

        files["flight.png"] = write_flight_png(directory / "flight.png", outcome, terrain)
    return files


