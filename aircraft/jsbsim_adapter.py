"""The one module that speaks JSBSim: every property string and every unit conversion lives here.

JSBSim works in ft, deg, kt and geodetic coordinates; the rest of the project in SI, radians and
local ENU metres about a reference point. Local ENU <-> geodetic is a flat-earth (local tangent
plane) mapping with the WGS-84 meridian and prime-vertical radii of curvature at the reference
latitude (e.g. Stevens, Lewis & Johnson, *Aircraft Control and Simulation*, 3rd ed., Wiley 2016,
§1.7, doi:10.1002/9781119174882); its inverse is exact, so a round trip is exact to rounding.
Heading: JSBSim's compass heading psi (from true north, clockwise) is ``yaw = pi/2 - psi`` in ENU.

A map with a geo-reference brings its own frame (:class:`GeodeticFrame`, e.g.
:class:`planners.geoframe.GridFrame`): the map's CRS through pyproj, with the grid convergence
and scale applied to velocities, headings and the wind, so that JSBSim flies where the map is.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import jsbsim

from aircraft.autopilot import Controls
from aircraft.types import AircraftState, InitialCondition, TrimError
from flightworthy.geodesy import DEFAULT_LON_LAT_DEG, radii_of_curvature_m

FT_M = 0.3048
KT_MPS = 1852.0 / 3600.0

# MIL-F-8785C turbulence: probability-of-exceedance index and wind speed at 20 ft (kt) per level.
_TURBULENCE = {"light": (3, 15.0), "moderate": (4, 30.0), "severe": (6, 45.0)}
_TURB_MILSPEC = 3
_TURB_TUSTIN = 4


@dataclass(frozen=True)
class GeodeticReference:
    """The geodetic point the local ENU origin sits at; ENU z = altitude above sea level - alt_m."""

    lat_deg: float = DEFAULT_LON_LAT_DEG[1]
    lon_deg: float = DEFAULT_LON_LAT_DEG[0]
    alt_m: float = 0.0

    def radii_m(self) -> tuple[float, float]:
        """Meridian (north) and prime-vertical-times-cos(lat) (east) metres per radian."""
        return _radii_m(self.lat_deg, self.alt_m)

    # The GeodeticFrame methods: a tangent plane, true north along y, no scale.
    def enu_to_geodetic(self, x_m: float, y_m: float, z_m: float) -> tuple[float, float, float]:
        return enu_to_geodetic(x_m, y_m, z_m, self)

    def geodetic_to_enu(self, lat_deg: float, lon_deg: float, alt_m: float) -> tuple[float, float, float]:
        return geodetic_to_enu(lat_deg, lon_deg, alt_m, self)

    def jacobian(self, x_m: float, y_m: float, z_m: float) -> tuple[float, float, float, float]:
        return 1.0, 0.0, 0.0, 1.0

    def true_to_grid(self, x_m: float, y_m: float, z_m: float, east: float, north: float) -> tuple[float, float]:
        return east, north

    def grid_to_true(self, x_m: float, y_m: float, z_m: float, vx: float, vy: float) -> tuple[float, float]:
        return vx, vy

    def grid_yaw(self, x_m: float, y_m: float, z_m: float, true_yaw_rad: float) -> float:
        return true_yaw_rad

    def true_yaw(self, x_m: float, y_m: float, z_m: float, grid_yaw_rad: float) -> float:
        return grid_yaw_rad


class GeodeticFrame(Protocol):
    """Where the local ENU frame is on Earth, for JSBSim (which flies in latitude, longitude and true
    north). Positions: ENU <-> (latitude deg, longitude deg, altitude m); horizontal vectors and
    yaw angles between true east/north and the frame's x/y at a point. ``alt_m``: ENU z is the
    altitude above sea level less ``alt_m``."""

    alt_m: float

    def enu_to_geodetic(self, x_m: float, y_m: float, z_m: float) -> tuple[float, float, float]: ...
    def geodetic_to_enu(self, lat_deg: float, lon_deg: float, alt_m: float) -> tuple[float, float, float]: ...
    def jacobian(self, x_m: float, y_m: float, z_m: float) -> tuple[float, float, float, float]:
        """``(g00, g01, g10, g11)``: a true (east, north) vector reads ``(g00 e + g01 n, g10 e + g11 n)``."""
    def true_to_grid(self, x_m: float, y_m: float, z_m: float, east: float, north: float) -> tuple[float, float]: ...
    def grid_to_true(self, x_m: float, y_m: float, z_m: float, vx: float, vy: float) -> tuple[float, float]: ...
    def grid_yaw(self, x_m: float, y_m: float, z_m: float, true_yaw_rad: float) -> float: ...
    def true_yaw(self, x_m: float, y_m: float, z_m: float, grid_yaw_rad: float) -> float: ...


@functools.lru_cache(maxsize=64)
def _radii_m(lat_deg: float, alt_m: float) -> tuple[float, float]:
    meridian, normal = radii_of_curvature_m(lat_deg)
    return meridian + alt_m, (normal + alt_m) * math.cos(math.radians(lat_deg))


def enu_to_geodetic(x_m: float, y_m: float, z_m: float, ref: GeodeticReference) -> tuple[float, float, float]:
    """Local ENU metres -> (latitude deg, longitude deg, altitude above sea level m)."""
    north_m_per_rad, east_m_per_rad = ref.radii_m()
    return (
        ref.lat_deg + math.degrees(y_m / north_m_per_rad),
        ref.lon_deg + math.degrees(x_m / east_m_per_rad),
        ref.alt_m + z_m,
    )


def geodetic_to_enu(lat_deg: float, lon_deg: float, alt_m: float, ref: GeodeticReference) -> tuple[float, float, float]:
    """(latitude deg, longitude deg, altitude above sea level m) -> local ENU metres."""
    north_m_per_rad, east_m_per_rad = ref.radii_m()
    return (
        math.radians(lon_deg - ref.lon_deg) * east_m_per_rad,
        math.radians(lat_deg - ref.lat_deg) * north_m_per_rad,
        alt_m - ref.alt_m,
    )


class _SilentLogger(jsbsim.FGLogger):
    """Drops every JSBSim log record: library code is silent."""

    def set_level(self, level) -> None:
        pass

    def file_location(self, filename, line) -> None:
        pass

    def message(self, message) -> None:
        pass

    def format(self, format) -> None:
        pass

    def flush(self) -> None:
        pass


_LOGGER = _SilentLogger()


def create_fdm(model: str, model_dir: Path | None, dt_s: float) -> jsbsim.FGFDMExec:
    """A silent FGFDMExec with ``model`` loaded (``model_dir`` None: JSBSim's bundled models)."""
    jsbsim.set_logger(_LOGGER)
    fdm = jsbsim.FGFDMExec(jsbsim.get_default_root_dir())
    fdm.set_debug_level(0)
    if model_dir is not None:
        # Project models: <model_dir>/<model>/<model>.xml; engines from <model>/Engines, then the wheel.
        fdm.set_aircraft_path(str(model_dir))
    if not fdm.load_model(model):
        raise FileNotFoundError(f"JSBSim could not load model {model!r} from {model_dir or 'the bundled models'}")
    fdm.disable_output()
    fdm.set_dt(dt_s)  # simulation/dt is read-only
    return fdm


def set_initial_condition(fdm, initial: InitialCondition, ref: GeodeticFrame, terrain_m: float) -> None:
    """``initial`` (ENU, its course in the frame's axes) as JSBSim's initial condition (geodetic, true heading)."""
    x, y, z = (float(v) for v in initial.position_m)
    lat, lon, alt = ref.enu_to_geodetic(x, y, z)
    fdm["ic/lat-geod-deg"] = lat
    fdm["ic/long-gc-deg"] = lon
    fdm["ic/terrain-elevation-ft"] = (terrain_m + ref.alt_m) / FT_M
    fdm["ic/h-sl-ft"] = alt / FT_M
    fdm["ic/vt-fps"] = initial.airspeed_mps / FT_M
    fdm["ic/psi-true-deg"] = math.degrees(math.pi / 2 - ref.true_yaw(x, y, z, initial.course_rad)) % 360.0
    fdm["ic/gamma-deg"] = math.degrees(initial.flight_path_rad)
    fdm["ic/phi-deg"] = 0.0
    fdm.run_ic()
    fdm["propulsion/set-running"] = -1  # all engines running


def set_mixture(fdm, mixture: float) -> None:
    fdm["fcs/mixture-cmd-norm"] = mixture


def get_mixture(fdm) -> float:
    return fdm["fcs/mixture-cmd-norm"]


def trim(fdm, where: str) -> None:
    """Full trim (do_trim(1)); :class:`TrimError` naming ``where`` if JSBSim cannot trim."""
    try:
        fdm.do_trim(1)
    except jsbsim.TrimFailureError as error:
        raise TrimError(f"JSBSim could not trim {fdm.get_model_name()} {where}") from error


def read_controls(fdm) -> Controls:
    return Controls(
        aileron=fdm["fcs/aileron-cmd-norm"],
        elevator=fdm["fcs/elevator-cmd-norm"],
        rudder=fdm["fcs/rudder-cmd-norm"],
        throttle=fdm["fcs/throttle-cmd-norm"],
    )


def set_terrain_m(fdm, terrain_m: float, ref: GeodeticReference) -> None:
    fdm["position/terrain-elevation-asl-ft"] = (terrain_m + ref.alt_m) / FT_M


def set_wind(fdm, east_mps: float, north_mps: float) -> None:
    """Steady wind as the air-mass velocity (where it blows TO). Must be set after trimming."""
    fdm["atmosphere/wind-east-fps"] = east_mps / FT_M
    fdm["atmosphere/wind-north-fps"] = north_mps / FT_M
    fdm["atmosphere/wind-down-fps"] = 0.0


def set_turbulence(fdm, level: str, *, model: str = "milspec") -> None:
    """``level`` none/light/moderate/severe with JSBSim's Milspec (Dryden) or Tustin model."""
    if level == "none":
        fdm["atmosphere/turbulence/milspec/severity"] = 0
        fdm["atmosphere/turbulence/milspec/windspeed_at_20ft_AGL-fps"] = 0.0
        fdm["atmosphere/turb-type"] = 0
        return
    if level not in _TURBULENCE:
        raise ValueError(f"turbulence must be one of none, {', '.join(_TURBULENCE)}; got {level!r}")
    severity, wind20_kt = _TURBULENCE[level]
    fdm["atmosphere/turb-type"] = _TURB_MILSPEC if model == "milspec" else _TURB_TUSTIN
    fdm["atmosphere/turbulence/milspec/windspeed_at_20ft_AGL-fps"] = wind20_kt * KT_MPS / FT_M
    fdm["atmosphere/turbulence/milspec/severity"] = severity


def set_seed(fdm, seed: int) -> None:
    """Seed JSBSim's generators (simulation and atmosphere) so a seed fixes the turbulence."""
    value = int(seed) % 2_147_483_647
    fdm["simulation/randomseed"] = value
    fdm["atmosphere/randomseed"] = value


def read_position_m(fdm, ref: GeodeticFrame) -> tuple[float, float, float]:
    return ref.geodetic_to_enu(fdm["position/lat-geod-deg"], fdm["position/long-gc-deg"], fdm["position/h-sl-ft"] * FT_M)


def wind_in_frame(ref: GeodeticFrame, x: float, y: float, z: float, east_mps: float, north_mps: float) -> tuple[float, float]:
    """A true east/north vector in the frame's axes (the tangent plane's are true)."""
    return ref.true_to_grid(x, y, z, east_mps, north_mps)


def read_state(fdm, ref: GeodeticFrame, terrain_m: float, position_m=None) -> AircraftState:
    """The aircraft state in ENU (velocity and yaw in the frame's axes); ``position_m`` if the caller has just read it."""
    x, y, z = read_position_m(fdm, ref) if position_m is None else position_m
    vx, vy = ref.true_to_grid(x, y, z, fdm["velocities/v-east-fps"] * FT_M, fdm["velocities/v-north-fps"] * FT_M)
    wx, wy = wind_in_frame(ref, x, y, z, fdm["atmosphere/total-wind-east-fps"] * FT_M, fdm["atmosphere/total-wind-north-fps"] * FT_M)
    return AircraftState(
        t_s=fdm.get_sim_time(),
        position_m=(x, y, z),
        velocity_mps=(vx, vy, -fdm["velocities/v-down-fps"] * FT_M),
        roll_rad=fdm["attitude/phi-rad"],
        pitch_rad=fdm["attitude/theta-rad"],
        yaw_rad=math.remainder(ref.grid_yaw(x, y, z, math.pi / 2 - fdm["attitude/psi-rad"]), 2 * math.pi),
        airspeed_mps=fdm["velocities/vt-fps"] * FT_M,
        terrain_m=terrain_m,
        wind_mps=(wx, wy, -fdm["atmosphere/total-wind-down-fps"] * FT_M),
    )


class FastIO:
    """Pre-bound JSBSim property nodes for the plant's 120 Hz loop.

    ``fdm[name]`` looks the property up by its string on every access; a bound node accessor
    (``FGPropertyManager.get_node(name).get_double_value``) skips that lookup (about 3x cheaper
    per property). Values and units are those of :func:`read_state` (and of the autopilot's
    :class:`~aircraft.autopilot.Measurements`).
    Build it after the model is loaded (one per FGFDMExec).
    """

    _READ = ("position/lat-geod-deg", "position/long-gc-deg", "position/h-sl-ft", "velocities/v-east-fps",
             "velocities/v-north-fps", "velocities/v-down-fps", "attitude/phi-rad", "attitude/theta-rad",
             "attitude/psi-rad", "velocities/vt-fps", "aero/alpha-rad", "aero/beta-rad", "velocities/p-rad_sec",
             "velocities/q-rad_sec", "velocities/r-rad_sec")
    _WRITE = ("fcs/aileron-cmd-norm", "fcs/elevator-cmd-norm", "fcs/rudder-cmd-norm", "fcs/throttle-cmd-norm",
              "position/terrain-elevation-asl-ft")
    _WIND = ("atmosphere/total-wind-east-fps", "atmosphere/total-wind-north-fps", "atmosphere/total-wind-down-fps")

    def __init__(self, fdm, ref: GeodeticFrame):
        manager = fdm.get_property_manager()
        self._get = tuple(manager.get_node(name).get_double_value for name in self._READ)
        self._get_wind = tuple(manager.get_node(name).get_double_value for name in self._WIND)
        (self.set_aileron, self.set_elevator, self.set_rudder, self.set_throttle,
         self._set_terrain_ft) = (manager.get_node(name).set_double_value for name in self._WRITE)
        self._ref = ref
        if type(ref) is GeodeticReference:  # the tangent plane inline (flights without geo-reference, as before)
            self._north_m_per_rad, self._east_m_per_rad = ref.radii_m()
        else:
            self.read = self._read_frame

    def set_terrain_m(self, terrain_m: float) -> None:
        self._set_terrain_ft((terrain_m + self._ref.alt_m) / FT_M)

    def wind_mps(self, x: float, y: float, z: float) -> tuple[float, float, float]:
        """The air mass's velocity at the aircraft (steady wind and turbulence) in the frame's axes, m/s."""
        east, north, down = (get() * FT_M for get in self._get_wind)
        return (*wind_in_frame(self._ref, x, y, z, east, north), -down)

    def read(self) -> tuple[float, ...]:
        """``(x, y, z, vx, vy, vz, roll, pitch, yaw, airspeed, flight_path, alpha, beta, p, q, r)`` in ENU/SI/rad."""
        g = self._get
        lat, lon, h_ft, ve, vn, vd, phi, theta = g[0](), g[1](), g[2](), g[3](), g[4](), g[5](), g[6](), g[7]()
        psi, vt, alpha, beta, p, q, r = g[8](), g[9](), g[10](), g[11](), g[12](), g[13](), g[14]()
        ref = self._ref
        # The arithmetic of geodetic_to_enu and read_state, term by term.
        x = math.radians(lon - ref.lon_deg) * self._east_m_per_rad
        y = math.radians(lat - ref.lat_deg) * self._north_m_per_rad
        z = h_ft * FT_M - ref.alt_m
        v_up = -vd
        return (x, y, z, ve * FT_M, vn * FT_M, -vd * FT_M, phi, theta,
                math.remainder(math.pi / 2 - psi, 2 * math.pi), vt * FT_M,
                math.atan2(v_up, math.hypot(ve, vn)), alpha, beta, p, q, r)

    def _read_frame(self) -> tuple[float, ...]:
        """:meth:`read` through a :class:`GeodeticFrame`: position, velocity and yaw in its axes."""
        g = self._get
        lat, lon, h_ft, ve, vn, vd, phi, theta = g[0](), g[1](), g[2](), g[3](), g[4](), g[5](), g[6](), g[7]()
        psi, vt, alpha, beta, p, q, r = g[8](), g[9](), g[10](), g[11](), g[12](), g[13](), g[14]()
        ref = self._ref
        x, y, z = ref.geodetic_to_enu(lat, lon, h_ft * FT_M)
        g00, g01, g10, g11 = ref.jacobian(x, y, z)
        ve_mps, vn_mps = ve * FT_M, vn * FT_M
        true_yaw = math.pi / 2 - psi
        c, s = math.cos(true_yaw), math.sin(true_yaw)
        return (x, y, z, g00 * ve_mps + g01 * vn_mps, g10 * ve_mps + g11 * vn_mps, -vd * FT_M, phi, theta,
                math.remainder(math.atan2(g10 * c + g11 * s, g00 * c + g01 * s), 2 * math.pi), vt * FT_M,
                math.atan2(-vd, math.hypot(ve, vn)), alpha, beta, p, q, r)
