"""The export façade: a planned path and/or a flown track of a scenario written in one of the formats of
:data:`pipeline.export.formats.FORMATS` (each row names its writer; the built-in writers are here).

Positions go from the scenario's ENU frame to WGS-84 latitude/longitude through the terrain's
geo-reference (:mod:`planners.georef`); altitudes stay metres above the DEM's datum (mean sea
level). A scenario without geo-reference is placed where JSBSim flies it, at its default point
(45 deg N, 7 deg E, local flat earth), and :attr:`ExportResult.notes` says so. Mission formats
(``qgc-plan``, ``mavlink-wpl``) need a planned path, ``tacview`` a flown track; ``kml`` and
``geojson`` take whatever is given, with the checker's violations as points. Every mission export
is checked (:func:`pipeline.export.mission.check_mission`).
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from flightworthy.plugins import load_plugin
from pipeline.config.scenario import Scenario
from pipeline.errors import ConfigError
from pipeline.export.formats import DEFAULT_TOLERANCE_M, EITHER, FLIGHT, FORMATS, PLAN
from pipeline.export.geodata import Line, Marker, geojson_dict, kml_text
from pipeline.export.mavlink import qgc_plan, wpl_text
from pipeline.export.mission import MissionCheck, check_mission, mission_waypoints
from pipeline.export.tacview import acmi_text
from pipeline.flyability.checker import FLOWN_TOLERANCE, check
from pipeline.flyability.limits import judging_limits
from pipeline.flyability.report import cruise_speed_mps
from pipeline.flyability.trajectory import Trajectory, read_flight_csv, trajectory_from_path
from pipeline.io import write_text_atomic
from planners.georef import DEFAULT_LON_LAT_DEG, GeoReference, default_reference

NO_GEO_NOTE = ("the scenario has no geo-reference: positions are placed at JSBSim's default point "
               f"({DEFAULT_LON_LAT_DEG[1]:g} N, {DEFAULT_LON_LAT_DEG[0]:g} E) on a local flat earth")


@dataclass(frozen=True)
class Track:
    """A flown track in ENU: times, positions, attitude (ENU yaw from east, counter-clockwise) and airspeed."""

    t_s: np.ndarray
    position_m: np.ndarray
    roll_rad: np.ndarray
    pitch_rad: np.ndarray
    yaw_rad: np.ndarray
    airspeed_mps: np.ndarray
    velocity_mps: np.ndarray | None = None

    def trajectory(self) -> Trajectory:
        return Trajectory(t_s=self.t_s, position_m=self.position_m, velocity_mps=self.velocity_mps)


@dataclass(frozen=True)
class ExportInput:
    """What a format's writer gets: the scenario and its frame on Earth, the plan (ENU samples) and its
    checked mission when the format takes a plan, the flown track, and the mission's return-to-launch flag."""

    scenario: Scenario
    geo: GeoReference
    planned_m: np.ndarray | None = None
    track: Track | None = None
    mission: MissionCheck | None = None
    rtl: bool = False

    @property
    def title(self) -> str:
        return f"flightworthy: {self.scenario.name}"

    def lla(self, position_m) -> np.ndarray:
        """ENU positions as (latitude deg, longitude deg, altitude m) rows."""
        return to_lla(self.geo, position_m)

    def mission_lla(self) -> tuple[np.ndarray, np.ndarray]:
        """The mission's waypoints and its home (the start on the ground) as (lat, lon, alt)."""
        start = self.mission.waypoints_m[0]
        home = self.lla([start[0], start[1], float(self.scenario.terrain.height(start[0], start[1]))])[0]
        return self.lla(self.mission.waypoints_m), home

    def map_content(self) -> tuple[list[Line], list[Marker]]:
        """The lines (plan, mission, flown track) and the checker's violations as points, for a map."""
        return _map_content(self.scenario, self.geo, self.planned_m, self.track, self.mission)


@dataclass(frozen=True)
class ExportResult:
    path: Path
    format: str
    mission: MissionCheck | None
    notes: tuple[str, ...]

    def to_dict(self) -> dict:
        return {"file": str(self.path), "format": self.format, "notes": list(self.notes),
                "mission": self.mission.to_dict() if self.mission is not None else None}


def check_formats(formats, *, have_plan: bool, have_flight: bool) -> None:
    """ConfigError before any work for an unknown format or one whose input is missing."""
    for fmt in formats:
        if fmt not in FORMATS:
            raise ConfigError(f"--export: unknown format '{fmt}' (known: {', '.join(FORMATS)})", key="export")
        needs = FORMATS[fmt].needs
        if needs == PLAN and not have_plan:
            raise ConfigError(f"--export {fmt}: a mission needs a planned path (path.json)", key="export")
        if needs == FLIGHT and not have_flight:
            raise ConfigError(f"--export {fmt}: a replay needs a flown track (flight.csv)", key="export")
        if needs == EITHER and not (have_plan or have_flight):
            raise ConfigError(f"--export {fmt}: needs a planned path or a flown track", key="export")


def export(fmt: str, out_path, *, scenario: Scenario, planned_m=None, track: Track | None = None,
           tolerance_m: float = DEFAULT_TOLERANCE_M, rtl: bool = False, mission: MissionCheck | None = None) -> ExportResult:
    """Write ``fmt`` to ``out_path`` (atomically); returns the file, the mission check and notes.

    ``mission`` is a mission already checked for this plan (:func:`plan_mission`), else it is built here
    for a format that takes a plan (a flight's replay gets none).
    """
    check_formats([fmt], have_plan=planned_m is not None, have_flight=track is not None)
    export_format = FORMATS[fmt]
    geo, notes = frame_of(scenario)
    planned = None if planned_m is None else np.asarray(planned_m, dtype=float)
    if export_format.needs == FLIGHT:
        mission = None
    elif planned is not None and mission is None:
        mission = plan_mission(scenario, planned, tolerance_m)
    writer = load_plugin(export_format.writer) if isinstance(export_format.writer, str) else export_format.writer
    text = writer(ExportInput(scenario, geo, planned, track, mission, rtl))
    return ExportResult(write_text_atomic(out_path, text), fmt, mission, notes + mission_notes(mission))


def mission_notes(mission: MissionCheck | None) -> tuple[str, ...]:
    """What the mission check found, one sentence each (or that the mission keeps the limits)."""
    if mission is None:
        return ()
    if mission.messages:
        return mission.messages
    return (f"the mission keeps the limits: {len(mission.waypoints_m)} waypoints, legs within "
            f"{mission.tolerance_m:g} m of the plan, fly-by turns at {mission.turn_radius_m:.0f} m radius, "
            f"at most {mission.deviation_max_m:.0f} m from the plan",)


def frame_of(scenario: Scenario):
    """The terrain's geo-reference, or JSBSim's default point with a note."""
    geo = getattr(scenario.terrain, "geo", None)
    if geo is not None:
        return geo, ()
    return default_reference(), (NO_GEO_NOTE,)


def true_heading_rad(scenario, track: Track) -> np.ndarray:
    """The track's true heading (clockwise from true north): its ENU yaw through the terrain's grid
    convergence (:meth:`planners.georef.GeoReference.true_heading_rad`, the conversion JSBSim flies
    with); a terrain without geo-reference is JSBSim's tangent plane, whose y axis is true north."""
    geo = getattr(scenario.terrain, "geo", None)
    if geo is None:
        return math.pi / 2.0 - track.yaw_rad
    try:
        return geo.true_heading_rad(track.position_m[:, 0], track.position_m[:, 1], track.yaw_rad)
    except ValueError as error:
        raise ConfigError(f"[terrain] file: {error}", key="terrain.file") from None


def to_lla(geo, position_m) -> np.ndarray:
    p = np.asarray(position_m, dtype=float).reshape(-1, 3)
    try:
        lon, lat = geo.enu_to_lonlat(p[:, 0], p[:, 1])
    except ValueError as error:
        raise ConfigError(f"[terrain] file: {error}", key="terrain.file") from None
    return np.column_stack([lat, lon, p[:, 2]])


def plan_mission(scenario: Scenario, planned_m, tolerance_m: float = DEFAULT_TOLERANCE_M) -> MissionCheck:
    """The mission's waypoints for a plan, checked against the scenario's terrain and judging limits."""
    planned = np.asarray(planned_m, dtype=float)
    waypoints = mission_waypoints(planned, tolerance_m)
    return check_mission(waypoints, scenario.terrain, judging_limits(scenario), planned_m=planned,
                         speed_mps=cruise_speed_mps(scenario), tolerance_m=tolerance_m)


# --- the built-in writers (pipeline.export.formats.FORMATS names them) ------------------------------


def qgc_plan_text(job: ExportInput) -> str:
    """QGroundControl's ``.plan`` (JSON) of the checked mission."""
    waypoints, home = job.mission_lla()
    return json.dumps(qgc_plan(waypoints, home, cruise_speed_mps=cruise_speed_mps(job.scenario), rtl=job.rtl), indent=2) + "\n"


def wpl_file_text(job: ExportInput) -> str:
    """``QGC WPL 110`` plain text of the checked mission."""
    waypoints, home = job.mission_lla()
    return wpl_text(waypoints, home, rtl=job.rtl)


def kml_file_text(job: ExportInput) -> str:
    return kml_text(job.title, *job.map_content())


def geojson_text(job: ExportInput) -> str:
    return json.dumps(geojson_dict(job.title, *job.map_content())) + "\n"


def acmi_file_text(job: ExportInput) -> str:
    """Tacview ACMI 2.2 of the flown track."""
    track = job.track
    heading = true_heading_rad(job.scenario, track)
    return acmi_text(track.t_s, job.lla(track.position_m), track.roll_rad, track.pitch_rad, heading,
                     track.airspeed_mps, name=job.scenario.aircraft.name, title=job.title)


def _map_content(scenario: Scenario, geo, planned, track, mission) -> tuple[list[Line], list[Marker]]:
    lines, markers = [], []
    limits = judging_limits(scenario)
    if planned is not None:
        lines.append(Line("planned path", to_lla(geo, planned)))
        lines.append(Line("mission", to_lla(geo, mission.path_m)))
        planned_check = check(trajectory_from_path(planned, cruise_speed_mps(scenario)), limits, scenario.terrain)
        markers += _markers(geo, planned_check, "planned")
        markers += _markers(geo, mission.result, "mission")
    if track is not None:
        lines.append(Line("flown track", to_lla(geo, track.position_m)))
        flown_check = check(track.trajectory(), limits, scenario.terrain, source="flown", tolerance=FLOWN_TOLERANCE,
                            plan_m=planned)
        markers += _markers(geo, flown_check, "flown")
    return lines, markers


def _markers(geo, result, source: str) -> list[Marker]:
    out = []
    for v in result.sustained:
        lla = to_lla(geo, v.start_position_m)[0]
        worst = math.degrees(v.worst) if v.unit == "rad" else v.worst
        limit = math.degrees(v.limit) if v.unit == "rad" else v.limit
        unit = "deg" if v.unit == "rad" else v.unit
        out.append(Marker(f"{source}: {v.kind}", f"{v.kind} {worst:.3g} {unit} (limit {limit:.3g} {unit}) "
                                                 f"from t = {v.t_start_s:.1f} s for {v.duration_s:.1f} s",
                          (float(lla[0]), float(lla[1]), float(lla[2]))))
    return out


def track_from_columns(columns: Mapping) -> Track:
    """A :class:`Track` from a flight log's columns (``flight.log.FLIGHT_COLUMNS`` names)."""
    t = np.asarray(columns["t_s"], dtype=float)
    position = np.column_stack([np.asarray(columns[k], dtype=float) for k in ("x_m", "y_m", "z_m")])
    velocity = None
    if all(k in columns for k in ("vx_mps", "vy_mps", "vz_mps")):
        velocity = np.column_stack([np.asarray(columns[k], dtype=float) for k in ("vx_mps", "vy_mps", "vz_mps")])
    return Track(t, position, *_attitude(columns, t, position, velocity), velocity)


def _attitude(columns: Mapping, t, position, velocity):
    """Roll, pitch, yaw and airspeed from the log, else from the velocity (roll 0, pitch = flight path)."""
    if velocity is None:
        velocity = np.gradient(position, t, axis=0) if len(t) > 1 else np.zeros_like(position)
    speed = np.linalg.norm(velocity, axis=1)
    derived = {
        "roll_rad": np.zeros(len(t)),
        "pitch_rad": np.arctan2(velocity[:, 2], np.hypot(velocity[:, 0], velocity[:, 1])),
        "yaw_rad": np.arctan2(velocity[:, 1], velocity[:, 0]),
        "airspeed_mps": speed,
    }
    return tuple(np.asarray(columns[k], dtype=float) if k in columns else derived[k] for k in derived)


def read_track(path, flown=None) -> Track:
    """A flight log (CSV with our columns; ``t_s, x_m, y_m, z_m`` at least) as a :class:`Track`;
    ``flown``: the log already read by :func:`read_flight_csv`."""
    if flown is None:
        flown = read_flight_csv(path)  # validates every used cell (ConfigError naming file, column, row)
    columns = {"t_s": flown.t_s, "x_m": flown.position_m[:, 0], "y_m": flown.position_m[:, 1], "z_m": flown.position_m[:, 2]}
    if flown.velocity_mps is not None:
        columns.update(vx_mps=flown.velocity_mps[:, 0], vy_mps=flown.velocity_mps[:, 1], vz_mps=flown.velocity_mps[:, 2])
    columns.update({name: getattr(flown, name) for name in ("roll_rad", "pitch_rad", "yaw_rad", "airspeed_mps")
                    if getattr(flown, name) is not None})
    return track_from_columns(columns)


