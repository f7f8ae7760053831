"""PX4 ULog flight logs (``.ulg``) as checker trajectories: the log's best position topic in the scenario's
frame, and the part of the log the vehicle was airborne.

Positions, the first topic the log has with two valid samples (PX4 User Guide, "ULog File Format",
https://docs.px4.io/main/en/dev_log/ulog_file_format.html; the topics' fields are PX4's uORB messages):

1. ``vehicle_global_position``: WGS-84 ``lat``, ``lon`` (deg), ``alt`` (m above mean sea level);
   ``vel_n``/``vel_e``/``vel_d`` when the message has them (PX4 before v1.14);
2. ``vehicle_local_position`` with its reference (samples with ``xy_global`` and ``z_global``):
   ``x`` north, ``y`` east, ``z`` down from ``ref_lat``/``ref_lon``/``ref_alt``, mapped back to
   latitude/longitude as PX4 maps them (azimuthal equidistant on a sphere of 6 371 000 m, PX4's
   ``MapProjection``), altitude ``ref_alt - z``; ``vx``/``vy``/``vz`` (north, east, down);
3. GPS, ``vehicle_gps_position`` else ``sensor_gps`` (samples with a 3-D fix, ``fix_type >= 3``):
   ``latitude_deg``/``longitude_deg``/``altitude_msl_m``, or the older ``lat``/``lon`` (1e-7 deg)
   and ``alt`` (mm); ``vel_n_m_s``/``vel_e_m_s``/``vel_d_m_s`` where ``vel_ned_valid``.

The lowest instance of a topic is read. Latitude and longitude go to ENU through the terrain's
geo-reference (:mod:`planners.georef`; a terrain without one is at the default point, as JSBSim
flies it), true north/east velocities through its grid Jacobian (the grid convergence and scale).
Times are seconds from the log's start (its header timestamp), the time base of PX4's Flight Review.

Values go through the CSV reader's checks (:func:`pipeline.flyability.trajectory.check_log_values`
on every used sample: finite, bounded; latitudes in [-90, 90] and longitudes in [-180, 180] deg
here), the judged part through its physics checks (:func:`~pipeline.flyability.trajectory.check_log_physics`:
time steps, jumps, repeated samples; :mod:`pipeline.flyability.log_part`).

Airborne (:attr:`UlogFlight.airborne`): where ``vehicle_land_detected`` says ``landed`` is 0, else
where the vehicle is more than :data:`AIRBORNE_HEIGHT_M` above its take-off point (the first
sample) or faster than :data:`AIRBORNE_SPEED_MPS` over the ground; the longest such interval.
Parsed with pyulog (the ``geo`` extra).
"""

from __future__ import annotations

import contextlib
import io
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pipeline.config import bounds
from pipeline.errors import ConfigError
from pipeline.flyability.trajectory import Trajectory, check_log_physics, check_log_values
from planners.georef import default_reference

GLOBAL, LOCAL, GPS, SENSOR_GPS = "vehicle_global_position", "vehicle_local_position", "vehicle_gps_position", "sensor_gps"
POSITION_TOPICS = (GLOBAL, LOCAL, GPS, SENSOR_GPS)
LAND_TOPIC = "vehicle_land_detected"
TOPIC = GLOBAL  # the first choice
AIRBORNE_HEIGHT_M = 10.0  # above a GPS's vertical noise (a few metres) on the ground
AIRBORNE_SPEED_MPS = 10.0  # faster than a vehicle taxis or is carried; slower than any aircraft here flies
PX4_EARTH_RADIUS_M = 6_371_000.0  # PX4's CONSTANTS_RADIUS_OF_EARTH, the sphere of its local projection
MIN_FIX = 3  # a 3-D GPS fix


@dataclass(frozen=True)
class UlogFlight:
    """A ULog's positions (every valid sample of :attr:`topic`, in the scenario's frame; times from the
    log's start, :attr:`sample` the 1-based message number of each in its topic), the log's span, and
    the airborne interval (None: none found) with how it was found, or why none was."""

    trajectory: Trajectory
    topic: str
    sample: np.ndarray
    log_span_s: tuple[float, float]
    airborne: tuple[float, float] | None
    airborne_how: str


def read_ulog(path: str | Path, geo=None) -> Trajectory:
    """Every valid position sample of ``path`` as a :class:`Trajectory`, through the CSV reader's physics
    checks (ConfigError naming the file on bad input); the judged part: :mod:`pipeline.flyability.log_part`."""
    flight = read_ulog_flight(path, geo)
    check_log_physics(_columns(flight.trajectory), flight.sample, str(path))
    return flight.trajectory


def read_ulog_flight(path: str | Path, geo=None) -> UlogFlight:
    """``path``'s positions in ``geo``'s frame and its airborne part (module docstring); ConfigError naming
    the file (and the topic's field) on a missing, unreadable or non-physical log."""
    name = str(path)
    try:
        from pyulog import ULog  # noqa: PLC0415 (optional: the geo extra)
    except ImportError:
        raise ConfigError("reading a PX4 ULog needs pyulog (pip install 'flightworthy[geo]')", file=name) from None
    if not Path(path).is_file():
        raise ConfigError("file not found (or not a regular file)", file=name)
    try:
        with contextlib.redirect_stdout(io.StringIO()):  # pyulog prints its warnings on a damaged file
            log = ULog(name, [*POSITION_TOPICS, LAND_TOPIC])
    except Exception as error:  # noqa: BLE001 (pyulog raises bare exceptions on a corrupt file)
        raise ConfigError(f"not a readable ULog: {error}", file=name) from None
    start_us, end_us = int(log.start_timestamp), int(log.last_timestamp)
    found = _positions(log, start_us, end_us, name)
    if found is None:
        present = sorted({d.name for d in log.data_list if d.name in POSITION_TOPICS})
        raise ConfigError(f"the log has no positions: none of {', '.join(POSITION_TOPICS)} has two valid samples "
                          f"(present: {', '.join(present) or 'none'}; vehicle_local_position counts only with its global "
                          "reference, GPS only with a 3-D fix)", file=name, key=GLOBAL)
    topic, t_us, lat, lon, alt, ned, sample = found
    trajectory = _in_frame(topic, (t_us - start_us) * 1e-6, lat, lon, alt, ned, sample, geo, name)
    log_span_s = (0.0, max(end_us - start_us, 0) * 1e-6)
    airborne, how = _airborne(log, trajectory, start_us, end_us, log_span_s)
    return UlogFlight(trajectory, topic, sample, log_span_s, airborne, how)


def _columns(trajectory: Trajectory) -> dict[str, np.ndarray]:
    p = trajectory.position_m
    return {"t_s": trajectory.t_s, "x_m": p[:, 0], "y_m": p[:, 1], "z_m": p[:, 2]}


# ---------------------------------------------------------------------------------------------- positions


def _dataset(log, topic: str):
    found = [d for d in log.data_list if d.name == topic]
    return min(found, key=lambda d: d.multi_id).data if found else None


def _positions(log, start_us: int, end_us: int, name: str):
    """``(topic, t_us, lat_deg, lon_deg, alt_m, ned_mps or None, sample numbers)`` of the first topic with two
    valid samples (times within the log, strictly increasing), or None."""
    for topic, extract in ((GLOBAL, _global), (LOCAL, _local), (GPS, _gps), (SENSOR_GPS, _gps)):
        data = _dataset(log, topic)
        if data is None or "timestamp" not in data:
            continue
        got = extract(data, topic, name)
        if got is None:
            continue
        lat, lon, alt, ned, valid = got
        t_us = np.asarray(data["timestamp"], dtype=np.uint64).astype(np.int64)
        valid &= (t_us >= start_us) & (t_us <= end_us)  # a time stamp outside the log is a corrupt one
        keep = np.flatnonzero(valid)
        keep = keep[np.concatenate([[True], np.diff(t_us[keep]) > 0])] if keep.size else keep  # no new sample
        if keep.size >= 2:
            return (topic, t_us[keep], lat[keep], lon[keep], alt[keep], None if ned is None else ned[keep], keep + 1)
    return None


def _fields(data, topic: str, name: str, *fields: str) -> list[np.ndarray] | None:
    if not all(f in data for f in fields):
        return None
    return [np.asarray(data[f], dtype=float) for f in fields]


def _flag(data, field: str, n: int) -> np.ndarray:
    """A boolean field, all True when the message has no such field."""
    return np.asarray(data[field]).astype(bool) if field in data else np.ones(n, dtype=bool)


def _global(data, topic: str, name: str):
    got = _fields(data, topic, name, "lat", "lon", "alt")
    if got is None:
        return None
    lat, lon, alt = got
    valid = _flag(data, "lat_lon_valid", len(lat)) & _flag(data, "alt_valid", len(lat))
    ned = _fields(data, topic, name, "vel_n", "vel_e", "vel_d")
    return lat, lon, alt, None if ned is None else np.column_stack(ned), valid


def _local(data, topic: str, name: str):
    got = _fields(data, topic, name, "x", "y", "z", "ref_lat", "ref_lon", "ref_alt")
    if got is None:
        return None
    x, y, z, ref_lat, ref_lon, ref_alt = got
    n = len(x)
    valid = (_flag(data, "xy_valid", n) & _flag(data, "z_valid", n) & np.asarray(data.get("xy_global", np.zeros(n))).astype(bool)
             & np.asarray(data.get("z_global", np.zeros(n))).astype(bool))
    valid &= np.isfinite(ref_lat) & np.isfinite(ref_lon) & (np.abs(ref_lat) <= 90.0) & (np.abs(ref_lon) <= 180.0)
    for field, values in (("x", x), ("y", y), ("z", z)):  # metres from the reference: the CSV reader's bound
        beyond = np.flatnonzero(valid & ~(np.abs(values) <= bounds.MAX_COORDINATE_M))
        if beyond.size:
            i = int(beyond[0])
            raise ConfigError(f"{topic}.{field}, sample {i + 1}: {float(values[i])!r} m is beyond +-{bounds.MAX_COORDINATE_M:g} m",
                              file=name, key=f"{topic}.{field}")
    lat, lon = np.full(n, np.nan), np.full(n, np.nan)
    if valid.any():
        lat[valid], lon[valid] = _px4_reproject(x[valid], y[valid], ref_lat[valid], ref_lon[valid], name)
    ned = _fields(data, topic, name, "vx", "vy", "vz")
    if ned is not None:
        velocity_valid = _flag(data, "v_xy_valid", n) & _flag(data, "v_z_valid", n)
        ned = np.where(velocity_valid[:, None], np.column_stack(ned), np.nan)
    return lat, lon, ref_alt - z, ned, valid


def _px4_reproject(north_m, east_m, ref_lat, ref_lon, name: str) -> tuple[np.ndarray, np.ndarray]:
    """PX4's local (north, east) metres -> latitude/longitude: azimuthal equidistant on PX4's sphere about
    each sample's reference (pyproj, one projection per distinct reference)."""
    try:
        from pyproj import Proj  # noqa: PLC0415 (the geo extra, as pyulog)
    except ImportError:
        raise ConfigError("reading vehicle_local_position needs pyproj (pip install 'flightworthy[geo]')", file=name) from None
    lat, lon = np.empty(len(north_m)), np.empty(len(north_m))
    references = np.column_stack([ref_lat, ref_lon])
    for reference in np.unique(references, axis=0):
        at = np.all(references == reference, axis=1)
        proj = Proj(f"+proj=aeqd +lat_0={float(reference[0])!r} +lon_0={float(reference[1])!r} +R={PX4_EARTH_RADIUS_M} +x_0=0 +y_0=0")
        lon[at], lat[at] = proj(east_m[at], north_m[at], inverse=True)
    return lat, lon


def _gps(data, topic: str, name: str):
    n = len(data["timestamp"])
    if all(f in data for f in ("latitude_deg", "longitude_deg", "altitude_msl_m")):
        lat, lon, alt = _fields(data, topic, name, "latitude_deg", "longitude_deg", "altitude_msl_m")
    elif all(f in data for f in ("lat", "lon", "alt")):
        lat, lon, alt = _fields(data, topic, name, "lat", "lon", "alt")
        lat, lon, alt = lat * 1e-7, lon * 1e-7, alt * 1e-3  # int32 1e-7 deg and mm (PX4 before v1.14)
    else:
        return None
    valid = np.asarray(data["fix_type"]).astype(int) >= MIN_FIX if "fix_type" in data else np.ones(n, dtype=bool)
    ned = _fields(data, topic, name, "vel_n_m_s", "vel_e_m_s", "vel_d_m_s")
    if ned is not None:
        ned = np.where(_flag(data, "vel_ned_valid", n)[:, None], np.column_stack(ned), np.nan)
    return lat, lon, alt, ned, valid


def _in_frame(topic, t_s, lat, lon, alt, ned, sample, geo, name: str) -> Trajectory:
    """Latitude/longitude and true NED velocities in ``geo``'s frame, the values checked as a CSV's are."""
    field = {GLOBAL: ("lat", "lon", "alt", "vel_"), LOCAL: ("ref_lat/x", "ref_lon/y", "ref_alt/z", "v"),
             GPS: ("lat", "lon", "alt", "vel_"), SENSOR_GPS: ("lat", "lon", "alt", "vel_")}[topic]
    for values, label, limit, what in ((lat, field[0], 90.0, "latitude"), (lon, field[1], 180.0, "longitude")):
        bad = np.flatnonzero(~(np.abs(values) <= limit))
        if bad.size:
            i = int(bad[0])
            raise ConfigError(f"{topic}.{label}, sample {sample[i]}: {float(values[i])!r} is not a {what} "
                              f"(expected -{limit:g} to {limit:g} deg)", file=name, key=f"{topic}.{label}")
    frame = geo if geo is not None else default_reference()
    try:
        x, y = frame.lonlat_to_enu(lon, lat)
        jacobian = frame.grid_jacobian(x, y) if ned is not None else None
    except ValueError as error:
        raise ConfigError(str(error), file=name) from None
    labels = {"x_m": f"{topic}.{field[1]}", "y_m": f"{topic}.{field[0]}", "z_m": f"{topic}.{field[2]}"}
    values = {"t_s": t_s, "x_m": np.asarray(x, dtype=float), "y_m": np.asarray(y, dtype=float), "z_m": alt}
    velocity = None
    if ned is not None and np.all(np.isfinite(ned)):
        east, north = ned[:, 1], ned[:, 0]
        values.update(vx_mps=jacobian[:, 0, 0] * east + jacobian[:, 0, 1] * north,
                      vy_mps=jacobian[:, 1, 0] * east + jacobian[:, 1, 1] * north, vz_mps=-ned[:, 2])
        labels.update(vx_mps=f"{topic}.{field[3]}e", vy_mps=f"{topic}.{field[3]}n", vz_mps=f"{topic}.{field[3]}d")
    elif ned is not None and topic == GLOBAL:  # the message claims velocities for every sample: NaN is bad input
        values.update(vx_mps=ned[:, 1], vy_mps=ned[:, 0], vz_mps=ned[:, 2])
        labels.update(vx_mps=f"{topic}.vel_e", vy_mps=f"{topic}.vel_n", vz_mps=f"{topic}.vel_d")
    check_log_values(values, sample, name, labels)
    if "vx_mps" in values:
        velocity = np.column_stack([values["vx_mps"], values["vy_mps"], values["vz_mps"]])
    return Trajectory(t_s=t_s, position_m=np.column_stack([values["x_m"], values["y_m"], alt]), velocity_mps=velocity,
                      source_file=name)


# ---------------------------------------------------------------------------------------------- airborne


def _airborne(log, trajectory: Trajectory, start_us: int, end_us: int, log_span_s) -> tuple[tuple[float, float] | None, str]:
    data = _dataset(log, LAND_TOPIC)
    if data is not None and "landed" in data and "timestamp" in data:
        t_us = np.asarray(data["timestamp"], dtype=np.uint64).astype(np.int64)
        keep = (t_us >= start_us) & (t_us <= end_us)
        if keep.any():
            return _land_detector((t_us[keep] - start_us) * 1e-6, np.asarray(data["landed"])[keep].astype(bool), log_span_s)
    return _by_motion(trajectory)


def _longest(starts: np.ndarray, ends: np.ndarray) -> tuple[tuple[float, float], str]:
    k = int(np.argmax(ends - starts))
    more = f", the longest of {len(starts)} airborne intervals" if len(starts) > 1 else ""
    return (float(starts[k]), float(ends[k])), more


def _land_detector(t_s: np.ndarray, landed: np.ndarray, log_span_s) -> tuple[tuple[float, float] | None, str]:
    """The intervals between ``vehicle_land_detected`` messages saying ``landed`` 0 (a state holds until the next
    message; the last until the log ends)."""
    order = np.argsort(t_s, kind="stable")
    t_s, landed = t_s[order], landed[order]
    edges = np.concatenate([t_s, [log_span_s[1]]])
    flying = ~landed
    if not flying.any():
        return None, (f"vehicle_land_detected says landed throughout ({len(t_s)} messages, "
                      f"{t_s[0]:.2f} to {t_s[-1]:.2f} s)")
    change = np.diff(np.concatenate([[False], flying, [False]]).astype(int))
    starts, stops = edges[np.flatnonzero(change == 1)], edges[np.flatnonzero(change == -1)]
    interval, more = _longest(starts, stops)
    return interval, f"vehicle_land_detected says airborne (landed = 0){more}"


def _by_motion(trajectory: Trajectory) -> tuple[tuple[float, float] | None, str]:
    """Samples more than :data:`AIRBORNE_HEIGHT_M` above the first one or faster than :data:`AIRBORNE_SPEED_MPS`
    over the ground (the logged velocity, else the positions' rate of change)."""
    t, p = trajectory.t_s, trajectory.position_m
    height = p[:, 2] - p[0, 2]
    velocity = trajectory.velocity_mps if trajectory.velocity_mps is not None else np.gradient(p, t, axis=0)
    speed = np.hypot(velocity[:, 0], velocity[:, 1])
    flying = (height > AIRBORNE_HEIGHT_M) | (speed > AIRBORNE_SPEED_MPS)
    rule = (f"more than {AIRBORNE_HEIGHT_M:g} m above the take-off point (the first sample, {p[0, 2]:.1f} m) or faster "
            f"than {AIRBORNE_SPEED_MPS:g} m/s over the ground; the log has no {LAND_TOPIC}")
    if not flying.any():
        return None, f"never {rule} (at most {height.max():.1f} m above it, {speed.max():.1f} m/s)"
    change = np.diff(np.concatenate([[False], flying, [False]]).astype(int))
    first, last = np.flatnonzero(change == 1), np.flatnonzero(change == -1) - 1
    interval, more = _longest(t[first], t[last])
    return interval, f"airborne by its motion: {rule}{more}"
