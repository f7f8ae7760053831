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
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from aircraft.airframe import load_airframe
from aircraft.plant import TURBULENCE_LEVELS, Wind
from aircraft.point_mass import PointMassPlant, lags_of
from aircraft.types import InitialCondition
from flight.closed_loop import check_rates, fly, initial_condition
from flight.log import FlightLog, flight_csv_text, tracking_summary
from flight.reference import distinct_samples, reference_from_samples
from pipeline import interrupt
from pipeline.config.scenario import options_error, with_aircraft
from pipeline.config.settings import SettingsError
from pipeline.errors import ConfigError
from pipeline.flyability.termination import LogRecord, goal_radius_m, log_record
from pipeline.io import json_safe, write_json_atomic, write_text_atomic
from pipeline.registry import CONTROLLERS, PLANTS, PluginError, is_plugin, load_plugin, unknown_name
from planners.georef import DEFAULT_LON_LAT_DEG

TRACKING_SCHEMA_VERSION = 1
PATH_END_TOLERANCE_M = 0.01  # a path's ends are the scenario's start and goal, to rounding


@dataclass(frozen=True)
class FlightOutcome:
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
        samples = np.array(self.path_samples_m, dtype=float, copy=True)
        samples.setflags(write=False)
        object.__setattr__(self, "path_samples_m", samples)

    def settings(self) -> dict:
        return {
            "scenario": self.scenario, "aircraft": self.aircraft, "controller": self.controller, "plant": self.plant,
            "seed": self.seed, "wind_speed_mps": self.wind_speed_mps,
            "wind_from_deg": math.degrees(self.wind_from_rad) % 360.0, "turbulence": self.turbulence,
        }


def check_path_belongs(planned, scenario, file: str) -> None:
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


def make_controller(name: str, *, envelope, lags, options: Mapping, wind_mps, terrain, source: str | None = None,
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


def _start(reference, table, wind_mps) -> InitialCondition:
    """Trimmed on the path's start at the flight speed there, climbing no steeper than the aircraft
    can sustain at that altitude (a plan that starts steeper is then followed as well as it can be)."""
    here = table.at(float(reference.at(0.0).position_m[2]))
    initial = initial_condition(reference, here.cruise_speed_mps, wind_mps)
    gamma = min(max(initial.flight_path_rad, -here.max_descent_rad), here.max_climb_rad)
    return dataclasses.replace(initial, flight_path_rad=gamma)


def flight_limits(scenario, cruise_speed_mps: float, path_length_m: float) -> tuple[float, float]:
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


def _plant_dt_s(scenario, plant: str, aircraft_name: str) -> float:
    """The plant's step: the scenario's ``[flight] plant_rate_hz``, else the airframe's (JSBSim) or 120 Hz."""
    if scenario.flight.plant_rate_hz:
        return 1.0 / scenario.flight.plant_rate_hz
    if plant == "jsbsim":
        from aircraft.jsbsim_plant import plant_rate_hz  # noqa: PLC0415 (JSBSim only when flying it)

        return 1.0 / plant_rate_hz(aircraft_name)
    return 1.0 / 120.0


def check_controller_rate(scenario, *, aircraft: str | None = None, plant: str = "jsbsim") -> float:
    """The plant's step (s) after checking the controller rate against it: a ConfigError naming
    ``[controller] rate_hz``. ``fly`` calls it before planning, the flight before the controller is
    built (an NMPC may compile its QP first)."""
    dt_s = _plant_dt_s(scenario, plant, aircraft or scenario.aircraft.name)
    try:
        check_rates(scenario.controller.rate_hz, dt_s)
    except ValueError as error:
        raise ConfigError(f"[controller] rate_hz: {error}", file=scenario.source, key="controller.rate_hz") from None
    return dt_s


def fly_scenario(scenario, path_samples_m, *, aircraft: str | None = None, controller: str | None = None,
                 wind: tuple[float, float] | None = None, turbulence: str | None = None, seed: int,
                 plant: str = "jsbsim", callback=None, path_source: str | None = None) -> FlightOutcome:
    """Fly ``path_samples_m`` (n, 3) over ``scenario``'s terrain.

    ``wind`` is ``(speed_mps, from_rad)`` (meteorological: where it blows FROM, clockwise from
    north); ``aircraft``, ``controller``, ``wind`` and ``turbulence`` override the scenario's.
    ``path_source`` names the path's file in errors (a degenerate path is a ConfigError).
    """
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
    east, north = Wind(float(speed_mps), float(from_rad)).east_north_mps
    wind_mps = (east, north, 0.0)
    reference = _reference(path_samples_m, path_source)
    rate_hz = scenario.controller.rate_hz
    dt_s = check_controller_rate(scenario, aircraft=aircraft_name, plant=plant)  # before the controller is built
    controller_name = controller or scenario.controller.name
    options = scenario.controller.options if controller_name == scenario.controller.name else {}
    terrain = scenario.terrain
    control = make_controller(controller_name, envelope=envelope, lags=lags, options=options, wind_mps=wind_mps,
                              terrain=terrain, source=scenario.source, envelope_table=airframe.envelope_table)
    where = None
    if plant == "jsbsim":
        from aircraft.jsbsim_plant import JSBSimPlant  # noqa: PLC0415 (JSBSim only when flying it)

        geodetic, where = plant_reference(terrain, source=scenario.source)
        sim = JSBSimPlant(airframe, terrain, wind=Wind(float(speed_mps), float(from_rad)), turbulence=turbulence,
                          dt_s=dt_s, reference=geodetic)
    else:
        sim = PointMassPlant.from_airframe(airframe, wind_mps=wind_mps, terrain=terrain, dt_s=dt_s)
    radius_m, max_time_s = flight_limits(scenario, envelope.cruise_speed_mps, reference.length_m)

    def step(state, command, stats) -> None:
        interrupt.check()  # a Ctrl-C the controller's solver swallowed stops the flight at the next step
        if callback is not None:
            callback(state, command, stats)

    try:
        log = fly(sim, control, reference, initial=_start(reference, airframe.envelope_table, wind_mps),
                  seed=int(seed), controller_rate_hz=rate_hz, goal_radius_m=radius_m, max_time_s=max_time_s,
                  terrain=terrain, callback=step)
    finally:
        sim.close()
    interrupt.check()
    outcome = FlightOutcome(
        scenario=scenario.name, aircraft=aircraft_name, controller=controller_name, plant=plant, seed=int(seed),
        wind_speed_mps=float(speed_mps), wind_from_rad=float(from_rad), turbulence=turbulence,
        path_samples_m=np.asarray(path_samples_m, dtype=float), log=log, tracking={},
    )
    merged = len(path_samples_m) - len(distinct_samples(path_samples_m))  # repeated samples, flown as one
    record = log_record(log.columns, log.goal_radius_m)  # the log's first line says the same: they belong together
    object.__setattr__(outcome, "tracking", {**tracking_summary(log), **outcome.settings(),
                                             "path_samples_merged": merged, **(where or {}),
                                             "run_id": record.run_id, "log_rows": record.rows,
                                             "schema_version": TRACKING_SCHEMA_VERSION})
    return outcome


def plant_reference(terrain, *, source: str | None = None):
    """JSBSim's geodetic reference (the ENU origin's latitude and longitude) and what the report says of it
    (flat ``jsbsim_reference*`` keys, so that the report's tracking table shows them).

    A geo-referenced terrain puts the origin where its CRS says (:mod:`planners.georef`); JSBSim's
    own ENU <-> geodetic mapping is a WGS-84 local tangent plane about that point
    (:mod:`aircraft.jsbsim_adapter`), and ``jsbsim_reference_offset_max_m`` is how far that mapping puts the map's
    corners from their true place (docs/geo.md). Without geo-reference: JSBSim's default point.
    """
    from aircraft import jsbsim_adapter as js  # noqa: PLC0415 (JSBSim only when flying it)

    geo = getattr(terrain, "geo", None)
    if geo is None:
        lon_deg, lat_deg = DEFAULT_LON_LAT_DEG  # the point exports and ULog readers use for such a terrain too
        default = js.GeodeticReference(lat_deg=lat_deg, lon_deg=lon_deg, alt_m=0.0)
        return default, {"jsbsim_reference_lat_deg": default.lat_deg, "jsbsim_reference_lon_deg": default.lon_deg,
                         "jsbsim_reference": "default: the terrain has no geo-reference, JSBSim flies at its default point"}
    try:
        lon, lat = geo.origin_lonlat()
        reference = js.GeodeticReference(lat_deg=lat, lon_deg=lon, alt_m=0.0)
        offset_m = _ltp_offset_max_m(terrain, geo, reference, js)
    except ValueError as error:  # a projected CRS without pyproj
        raise ConfigError(f"[terrain] file: {error}", file=source, key="terrain.file") from None
    crs = geo.crs if len(geo.crs) < 80 else "its CRS (WKT in the settings)"
    return reference, {"jsbsim_reference_lat_deg": lat, "jsbsim_reference_lon_deg": lon,
                       "jsbsim_reference": f"the terrain's geo-reference, {crs}", "jsbsim_reference_offset_max_m": offset_m}


def _ltp_offset_max_m(terrain, geo, reference, js) -> float:
    """The largest distance, over the map's corners and edge midpoints, between the true geodetic
    position of a map point and the one JSBSim's local tangent plane gives it (metres)."""
    (x0, x1), (y0, y1) = terrain.x_bounds_m, terrain.y_bounds_m
    xs = np.array([x0, x1, x0, x1, 0.5 * (x0 + x1), 0.5 * (x0 + x1), x0, x1])
    ys = np.array([y0, y0, y1, y1, y0, y1, 0.5 * (y0 + y1), 0.5 * (y0 + y1)])
    lon, lat = geo.enu_to_lonlat(xs, ys)
    worst = 0.0
    for x, y, lo, la in zip(xs, ys, lon, lat):
        back_x, back_y, _ = js.geodetic_to_enu(float(la), float(lo), 0.0, reference)
        worst = max(worst, math.hypot(back_x - x, back_y - y))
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


def write_flight_outputs(directory: str | Path, outcome: FlightOutcome, *, terrain=None, plot: bool = True) -> dict:
    """Write ``flight.csv``, ``tracking.json`` and (with ``terrain``) ``flight.png``; returns their paths."""
    directory = Path(directory)
    files = {
        "flight.csv": write_flight_csv(directory / "flight.csv", outcome.log, outcome.tracking),
        "tracking.json": write_json_atomic(directory / "tracking.json", json_safe(dict(outcome.tracking))),
    }
    if plot and terrain is not None:
        from pipeline.plots.flight import write_flight_png  # noqa: PLC0415 (matplotlib only when drawing)

        files["flight.png"] = write_flight_png(directory / "flight.png", outcome, terrain)
    return files


