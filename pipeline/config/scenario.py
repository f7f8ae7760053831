"""Scenario files (TOML): validated at load into frozen, typed settings (schema: README, "Scenarios").

Validation is table-driven on the one settings engine (:mod:`flightworthy.settings`). Each
section is a dict of :class:`~flightworthy.settings.Field` specs (type, default, range, choices,
and the conversion between the file's units and the internal ones, e.g. degrees to radians) plus
the frozen dataclass it builds; :data:`SECTIONS` lists the optional sections. A new section is one
spec, one dataclass and one line in :data:`SECTIONS`; ``to_dict`` runs the same table backwards.
Names (planners, airframes, controllers, turbulence levels) come from :mod:`pipeline.registry`.
Every problem of a file is reported at once in one :class:`~pipeline.errors.ConfigError`, a line
each naming the file and the key, e.g. ``ridge.toml: [planner] unknown key 'swarm_sise'``.
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
import os
import re
import tomllib
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from aircraft.airframe import load_airframe
from flightworthy.protocols import Terrain
from flightworthy.settings import (
    INVALID,
    Field,
    Problem,
    Reader,
    SettingsError,
    build,
    degrees_in,
    degrees_out,
    describe,
    did_you_mean,
    nesting_depth,
    to_mapping,
)
from pipeline import registry
from pipeline.config import bounds
from pipeline.errors import ConfigError
from pipeline.inputs import document_bounds_problem, read_regular_bytes, regular_file, side_file_problem
from planners import dem as dem_io
from planners.fitness import CURVATURE_READINGS
from planners.optimizer import MAX_EVALUATIONS
from planners.raster import RASTER_SUFFIXES, load_raster, rasterio_available
from planners.terrain import GaussianPeaksTerrain, GridTerrain, random_peaks

LIMITS_MODES = ("paper", "aircraft")
BUDGETS = ("paper", "equal")
TERRAIN_KINDS = ("gaussian", "dem")
PACKAGE_PREFIX = "package:"
SERVICE_CEILING_MARGIN_M = 150.0  # ~500 ft below the service ceiling, where the climb rate is 100 ft/min
DEFAULT_WIND_FROM_DEG = 270.0  # a westerly, the mid-latitude prevailing wind; batch files share it
_NAME_PATTERN = re.compile(r"[a-z0-9_-]+")


class FrozenMapping(Mapping):
    """A read-only, picklable mapping (``options`` tables); nested tables and arrays are frozen too."""

    def __init__(self, data: Mapping | None = None):
        self._data = {str(k): _freeze(v) for k, v in (data or {}).items()}

    def __getitem__(self, key):
        return self._data[key]

    def __iter__(self):
        return iter(self._data)

    def __len__(self) -> int:
        return len(self._data)

    def __repr__(self) -> str:
        return f"FrozenMapping({self._data!r})"

    def __eq__(self, other) -> bool:
        return isinstance(other, Mapping) and dict(self.items()) == dict(other.items())

    def __hash__(self) -> int:
        return hash(tuple(sorted((k, repr(v)) for k, v in self._data.items())))

    def to_dict(self) -> dict:
        return {k: _thaw(v) for k, v in self._data.items()}


def _freeze(value):
    if isinstance(value, Mapping):
        return value if isinstance(value, FrozenMapping) else FrozenMapping(value)
    if isinstance(value, (list, tuple)):
        return tuple(_freeze(v) for v in value)
    return value


def _thaw(value):
    if isinstance(value, FrozenMapping):
        return value.to_dict()
    if isinstance(value, tuple):
        return [_thaw(v) for v in value]
    return value


# ----------------------------------------------------------------------------- settings objects


@dataclass(frozen=True)
class PlannerConfig:
    name: str = "ipso"
    budget: str = "paper"
    evaluations: int = 5000
    waypoints: int = 4
    samples: int = 100
    options: Mapping = field(default_factory=FrozenMapping)
    refine: str | None = None  # "nlp" | "none"; None: "nlp" in aircraft mode, "none" in paper mode

    def __post_init__(self) -> None:
        object.__setattr__(self, "options", _freeze(dict(self.options)))


@dataclass(frozen=True)
class FitnessConfig:
    """Settings of the paper-mode fitness: which reading of the curvature accumulation (planners.fitness)."""

    curvature_reading: str = "running_total_squared"


@dataclass(frozen=True)
class LimitsConfig:
    """``None`` = not overridden (the mode's own value applies)."""

    mode: str = "paper"
    max_curvature_per_m: float | None = None
    max_climb_rad: float | None = None
    max_descent_rad: float | None = None
    min_clearance_m: float | None = None
    planning_margin: float | None = None  # aircraft mode only; pipeline.flyability.limits.DEFAULT_PLANNING_MARGIN
    max_lateral_deviation_m: float | None = None  # the corridor around the plan (default: the airframe's)
    max_vertical_deviation_m: float | None = None


@dataclass(frozen=True)
class AircraftConfig:
    name: str = "c172p"


@dataclass(frozen=True)
class ControllerConfig:
    name: str = "nmpc"
    rate_hz: float = 10.0
    options: Mapping = field(default_factory=FrozenMapping)

    def __post_init__(self) -> None:
        object.__setattr__(self, "options", _freeze(dict(self.options)))


@dataclass(frozen=True)
class WindConfig:
    """``from_rad``: meteorological direction the wind blows FROM, clockwise from north."""

    speed_mps: float = 0.0
    from_rad: float = math.radians(DEFAULT_WIND_FROM_DEG)
    turbulence: str = "none"


@dataclass(frozen=True)
class FlightConfig:
    """0 = automatic (see the scenario schema)."""

    goal_radius_m: float = 0.0
    max_time_s: float = 0.0
    plant_rate_hz: float = 0.0  # 0: the airframe's rate (aircraft.jsbsim_plant.plant_rate_hz)


@dataclass(frozen=True)
class TerrainConfig:
    """How the terrain was built, for ``to_dict`` (provenance) and listings."""

    kind: str
    ceiling_m: float
    size_m: tuple[float, float]
    random_peaks: Mapping | None = None  # the seed spec of generated peaks
    file: str | None = None  # DEM: resolved file path or "package:<name>"
    crop_m: tuple[float, float, float, float] | None = None
    grid_sha256: str | None = None  # DEM: the grid actually used (axes and heights, after fill and crop)
    nodata_filled: int = 0
    crs: str | None = None  # DEM: [terrain] crs, the CRS of a file without one
    nodata: Mapping | None = None  # DEM: where heights were filled in (planners.dem.filled_summary), None: nowhere
    height_unit: str = "metre"  # DEM: the unit the file's heights were in (converted to metres)


@dataclass(frozen=True, eq=False)
class Scenario:
    """A validated scenario. ``terrain`` is a :mod:`planners.terrain` object; positions are ENU metres."""

    name: str
    description: str
    source: str
    terrain: Any
    ceiling_m: float
    start_m: tuple[float, float, float]
    goal_m: tuple[float, float, float]
    planner: PlannerConfig = PlannerConfig()
    limits: LimitsConfig = LimitsConfig()
    fitness: FitnessConfig = FitnessConfig()
    aircraft: AircraftConfig = AircraftConfig()
    controller: ControllerConfig = ControllerConfig()
    wind: WindConfig = WindConfig()
    flight: FlightConfig = FlightConfig()
    terrain_config: TerrainConfig | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "start_m", tuple(float(v) for v in self.start_m))
        object.__setattr__(self, "goal_m", tuple(float(v) for v in self.goal_m))

    def replace(self, **changes) -> Scenario:
        """A copy with fields replaced (``dataclasses.replace``), e.g. CLI overrides."""
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """The fully resolved settings, JSON-ready, keyed and in units as in the TOML file."""
        out: dict[str, Any] = {"name": self.name, "description": self.description, "source": self.source}
        out["terrain"] = _terrain_dict(self)
        out["start"] = {"position_m": list(self.start_m)}
        out["goal"] = {"position_m": list(self.goal_m)}
        for section, (_, spec) in SECTIONS.items():
            out[section] = _section_dict(getattr(self, section), spec)
        geo = getattr(self.terrain, "geo", None)
        if geo is not None:  # where on Earth start and goal are (absent: a terrain in local metres only)
            out["location"] = _location(geo, self.start_m, self.goal_m)
        return out


# ----------------------------------------------------------------------------- field specs


def _ordered_range(value) -> str | None:
    return None if value[0] <= value[1] else f"needs [low, high] with low <= high, got {list(value)}"


def _crop_order(value) -> str | None:
    x0, y0, x1, y1 = value
    return None if x0 < x1 and y0 < y1 else f"needs [x0, y0, x1, y1] with x0 < x1 and y0 < y1, got {list(value)}"


def _registered(kind: str) -> Callable[[str], str | None]:
    """A ``check`` that accepts the registry's names of ``kind`` (and its loadable plug-ins)."""
    return lambda value: registry.check_name(kind, value)


def _plant_rate(value) -> str | None:
    return None if value == 0 or value >= 20.0 else f"expected 0 (the airframe's rate) or 20 to 1000 Hz, got {value}"


def _dem_file(value) -> str | None:
    return None if value.strip() else "expected a file path or 'package:<name>', got an empty string"


def _crs_text(value) -> str | None:
    return None if value.strip() else "expected a CRS such as 'EPSG:32616', got an empty string"


def _scenario_name(value) -> str | None:
    return None if _NAME_PATTERN.fullmatch(value) else f"expected lower-case letters, digits, '_' or '-' (it names output folders), got '{value}'"


def _zero_or_at_least(minimum: float, unit: str) -> Callable[[float], str | None]:
    """A ``check`` for settings where 0 means automatic: any other value must be >= ``minimum``."""
    return lambda value: None if value == 0 or value >= minimum else f"expected 0 (automatic) or a value >= {minimum:g} {unit}, got {value:g}"


TOP_SPEC: dict[str, Field] = {
    "name": Field("string", max_length=bounds.MAX_NAME_CHARS, check=_scenario_name),
    "description": Field("string", default="", max_length=bounds.MAX_DESCRIPTION_CHARS),
}
POSITION_SPEC = {  # exactly one of them (_endpoint); lla and crs need a geo-referenced terrain (docs/geo.md)
    "position_m": Field("vector", default=None, length=3),
    "position_lla": Field("vector", default=None, length=3),
    "position_crs": Field("vector", default=None, length=3),
}
# Bounds: pipeline.config.bounds, each with its reason in docs/scenario-format.md ("Bounds").
_PEAK_HEIGHT = {"low": 0.0, "high": bounds.MAX_PEAK_HEIGHT_M}
_PEAK_SLOPE = {"low": bounds.MIN_PEAK_SLOPE_M, "high": bounds.MAX_PEAK_SLOPE_M}
PEAK_SPEC = {
    "x_m": Field("number"),  # within a map width of the map: checked with the map's size
    "y_m": Field("number"),
    "h_m": Field("number", **_PEAK_HEIGHT),
    "sx_m": Field("number", **_PEAK_SLOPE),
    "sy_m": Field("number", **_PEAK_SLOPE),
}
RANDOM_PEAKS_SPEC = {
    "count": Field("integer", low=1, high=bounds.MAX_PEAKS),
    "seed": Field("integer", low=0),
    "h_m": Field("vector", length=2, **_PEAK_HEIGHT, check=_ordered_range),
    "s_m": Field("vector", length=2, **_PEAK_SLOPE, check=_ordered_range),
}
TERRAIN_COMMON_SPEC = {
    "kind": Field("string", choices=TERRAIN_KINDS),
    "ceiling_m": Field("number", low=0.0, open_low=True, high=bounds.MAX_CEILING_M),
}
TERRAIN_KIND_SPECS: dict[str, dict[str, Field]] = {
    "gaussian": {
        "size_m": Field("vector", length=2, low=bounds.MIN_MAP_SIDE_M, high=bounds.MAX_MAP_SIDE_M),
        "peaks": Field("tables", default=None, max_length=bounds.MAX_PEAKS, spec=PEAK_SPEC),
        "random_peaks": Field("table", default=None, spec=RANDOM_PEAKS_SPEC),
    },
    "dem": {
        "file": Field("string", check=_dem_file),
        "crop_m": Field("vector", default=None, length=4, check=_crop_order),
        "crs": Field("string", default=None, check=_crs_text),
    },
}
PLANNER_SPEC = {
    "name": Field("string", default="ipso", max_length=bounds.MAX_PLUGIN_CHARS, check=_registered("planner")),
    "budget": Field("string", default="paper", choices=BUDGETS),
    "evaluations": Field("integer", default=5000, low=1, high=MAX_EVALUATIONS),
    "waypoints": Field("integer", default=4, low=1, high=bounds.MAX_WAYPOINTS),
    "samples": Field("integer", default=100, low=3, high=bounds.MAX_SAMPLES),
    "options": Field("mapping", default={}),
    "refine": Field("string", default=None, choices=registry.REFINEMENTS, nullable=True),
}
LIMITS_SPEC = {
    "mode": Field("string", default="paper", choices=LIMITS_MODES),
    "max_curvature_per_m": Field("number", default=None, low=bounds.MIN_CURVATURE_PER_M, high=bounds.MAX_CURVATURE_PER_M),
    "max_climb_deg": Field("number", default=None, low=bounds.MIN_SLOPE_LIMIT_DEG, high=90.0, attr="max_climb_rad", inward=degrees_in, outward=degrees_out),
    "max_descent_deg": Field("number", default=None, low=bounds.MIN_SLOPE_LIMIT_DEG, high=90.0, attr="max_descent_rad", inward=degrees_in, outward=degrees_out),
    "min_clearance_m": Field("number", default=None, low=0.0, high=bounds.MAX_CEILING_M),  # and below the ceiling
    "planning_margin": Field("number", default=None, low=bounds.MIN_PLANNING_MARGIN, high=1.0),
    "max_lateral_deviation_m": Field("number", default=None, low=bounds.MIN_CORRIDOR_M, high=bounds.MAX_CORRIDOR_M),
    "max_vertical_deviation_m": Field("number", default=None, low=bounds.MIN_CORRIDOR_M, high=bounds.MAX_CORRIDOR_M),
}
FITNESS_SPEC = {
    "curvature_reading": Field("string", default="running_total_squared", choices=CURVATURE_READINGS),
}
AIRCRAFT_SPEC = {"name": Field("string", default="c172p", max_length=bounds.MAX_NAME_CHARS, check=_registered("aircraft"))}
CONTROLLER_SPEC = {
    "name": Field("string", default="nmpc", max_length=bounds.MAX_PLUGIN_CHARS, check=_registered("controller")),
    "rate_hz": Field("number", default=10.0, low=bounds.MIN_RATE_HZ, high=bounds.MAX_RATE_HZ),
    "options": Field("mapping", default={}),
}
WIND_SPEC = {
    "speed_mps": Field("number", default=0.0, low=0.0, high=bounds.MAX_WIND_MPS),
    "from_deg": Field("number", default=DEFAULT_WIND_FROM_DEG, low=-360.0, high=360.0, attr="from_rad", inward=degrees_in, outward=degrees_out),
    "turbulence": Field("string", default="none", check=_registered("turbulence")),
}
GOAL_PERIODS = 3.0  # the automatic goal radius is at least 3 controller periods of flight at cruise speed
GOAL_FRACTION = 0.02  # ... or 2 % of the planned path's length


def automatic_goal_radius_m(cruise_speed_mps: float, rate_hz: float, length_m: float) -> float:
    """``[flight] goal_radius_m = 0``: ``max(3 x cruise speed / controller rate, 2 % of length_m)`` (the
    planned path's length; docs/flyability.md, "How the flight ended")."""
    return float(max(GOAL_PERIODS * cruise_speed_mps / rate_hz, GOAL_FRACTION * length_m))


FLIGHT_SPEC = {  # the goal radius is also smaller than the start-to-goal distance
    "goal_radius_m": Field("number", default=0.0, low=0.0, high=bounds.MAX_GOAL_RADIUS_M,
                           check=_zero_or_at_least(bounds.MIN_GOAL_RADIUS_M, "m")),
    "max_time_s": Field("number", default=0.0, low=0.0, high=bounds.MAX_FLIGHT_S, check=_zero_or_at_least(bounds.MIN_FLIGHT_S, "s")),
    "plant_rate_hz": Field("number", default=0.0, low=0.0, high=1000.0, check=_plant_rate),
}

# Optional sections: name -> (dataclass, spec). Scenario has a field of the same name for each.
SECTIONS: dict[str, tuple[type, dict[str, Field]]] = {
    "planner": (PlannerConfig, PLANNER_SPEC),
    "limits": (LimitsConfig, LIMITS_SPEC),
    "fitness": (FitnessConfig, FITNESS_SPEC),
    "aircraft": (AircraftConfig, AIRCRAFT_SPEC),
    "controller": (ControllerConfig, CONTROLLER_SPEC),
    "wind": (WindConfig, WIND_SPEC),
    "flight": (FlightConfig, FLIGHT_SPEC),
}
_TOP_TABLES = ("terrain", "start", "goal", *SECTIONS)


def config_error(file: str, problems) -> ConfigError:
    """One ConfigError carrying every problem of ``file``, each line prefixed with the file."""
    problems = tuple(problems)
    first = problems[0]
    return ConfigError(first.text, file=file, key=first.dotted_key, problems=[f"{file}: {p.text}" for p in problems])


def options_problems(error: SettingsError, section: str) -> list[Problem]:
    """A library's problems with ``[section] options`` (or its ``name``), placed in the scenario's sections."""
    return [
        Problem(section, p.key, p.message, p.about) if p.key == "name" and p.section == section
        else Problem(f"{section}.options", p.key, p.message, p.about)
        for p in error.problems
    ]


def options_error(error: SettingsError, file: str, section: str) -> ConfigError:
    """A library's :class:`SettingsError` about ``[section] options`` (or its name) as a ConfigError of ``file``."""
    return config_error(file, options_problems(error, section))


def _section_dict(obj, spec: Mapping[str, Field]) -> dict[str, Any]:
    return to_mapping(obj, spec, thaw=lambda v: _thaw(v) if isinstance(v, FrozenMapping) else v)


# ----------------------------------------------------------------------------- terrain


def _read_terrain(data, reader: Reader, base_dir: Path) -> tuple[Any, TerrainConfig] | None:
    """The terrain table validated and built; None (problems recorded) when it cannot be."""
    if not isinstance(data, dict):
        reader.fail("", "terrain", f"expected a table, got {describe(data)}")
        return None
    if "kind" not in data:
        reader.fail("terrain", None, "missing required key 'kind'")
        return None
    kind = reader.value(data["kind"], TERRAIN_COMMON_SPEC["kind"], "terrain", "kind")
    if kind is INVALID:
        return None
    values = reader.table(data, {**TERRAIN_COMMON_SPEC, **TERRAIN_KIND_SPECS[kind]}, "terrain")
    if values is None or any(v is INVALID for v in values.values()):
        return None
    if kind == "gaussian":
        return _gaussian_terrain(values, reader)
    return _dem_terrain(values, reader, base_dir)


def _gaussian_terrain(values, reader: Reader) -> tuple[GaussianPeaksTerrain, TerrainConfig] | None:
    listed, generated = values["peaks"], values["random_peaks"]
    if (listed is None) == (generated is None):
        reader.fail("terrain", None, "give exactly one of 'peaks' (a list) or 'random_peaks' (count, seed, h_m, s_m)")
        return None
    size = values["size_m"]
    if listed is not None and not _peak_centres_near(listed, size, reader):
        return None
    if listed is not None:
        peaks = np.array([[p["x_m"], p["y_m"], p["h_m"], p["sx_m"], p["sy_m"]] for p in listed], dtype=float).reshape(-1, 5)
    else:
        rng = np.random.default_rng(generated["seed"])
        peaks = random_peaks(generated["count"], generated["h_m"], generated["s_m"], size, rng)
    terrain = GaussianPeaksTerrain(size_m=size, peaks=peaks)
    spec = FrozenMapping(generated) if generated is not None else None
    return terrain, TerrainConfig(kind="gaussian", ceiling_m=values["ceiling_m"], size_m=size, random_peaks=spec)


def _peak_centres_near(peaks, size_m, reader: Reader) -> bool:
    """Every listed peak's centre within :data:`bounds.PEAK_CENTRE_MAP_WIDTHS` map widths of the map."""
    widths = bounds.PEAK_CENTRE_MAP_WIDTHS
    fine = True
    for i, peak in enumerate(peaks):
        for key, side in (("x_m", size_m[0]), ("y_m", size_m[1])):
            low, high = -widths * side, (1.0 + widths) * side
            if not low <= peak[key] <= high:
                reader.fail(f"terrain.peaks[{i}]", key, f"expected a centre within a map width of the map, "
                                                        f"in [{low:g}, {high:g}] m, got {peak[key]:g}")
                fine = False
    return fine


def _dem_extent_problem(terrain: Terrain) -> str | None:
    """A DEM whose extent or heights are beyond the bounds a Gaussian map has (None when fine)."""
    (x0, x1), (y0, y1) = terrain.x_bounds_m, terrain.y_bounds_m
    sides = (x1 - x0, y1 - y0)
    if not all(math.isfinite(v) and bounds.MIN_MAP_SIDE_M <= v <= bounds.MAX_MAP_SIDE_M for v in sides):
        return (f"the grid spans {sides[0]:g} m x {sides[1]:g} m; expected sides in "
                f"[{bounds.MIN_MAP_SIDE_M:g}, {bounds.MAX_MAP_SIDE_M:g}] m")
    low, high = float(np.min(terrain.z_m)), float(np.max(terrain.z_m))
    if not (math.isfinite(low) and math.isfinite(high) and -bounds.MAX_PEAK_HEIGHT_M <= low and high <= bounds.MAX_PEAK_HEIGHT_M):
        return f"heights from {low:g} to {high:g} m; expected within +-{bounds.MAX_PEAK_HEIGHT_M:g} m"
    return None


def _dem_terrain(values, reader: Reader, base_dir: Path) -> tuple[GridTerrain, TerrainConfig] | None:
    ref, crop, crs = values["file"], values["crop_m"], values["crs"]
    problem = crs_problem(crs) if crs is not None else None
    if problem:  # for every command, before the grid is read (EPSG:999999 planned, and only fly refused it)
        reader.fail("terrain", "crs", problem)
        return None
    try:
        if ref.startswith(PACKAGE_PREFIX):
            name = ref[len(PACKAGE_PREFIX):]
            if name not in dem_io.package_dem_names():
                reader.fail("terrain", "file", f"unknown package DEM '{name}' (known: {', '.join(dem_io.package_dem_names())})")
                return None
            dem = dem_io.load_package_dem(name)
            resolved = ref
        else:
            path = Path(ref) if Path(ref).is_absolute() else base_dir / ref
            problem = _dem_file_problem(path)
            if problem:
                reader.fail("terrain", "file", problem)
                return None
            if path.suffix.lower() not in (".asc", ".npz", *RASTER_SUFFIXES):
                reader.fail("terrain", "file", f"unsupported DEM format '{path.suffix}' (expected .asc, .npz or a "
                                               f"GDAL raster: {', '.join(RASTER_SUFFIXES)}): {path}")
                return None
            dem = _load_dem_file(path, crs)
            resolved = str(path)
    except (ValueError, OverflowError) as error:
        reader.fail("terrain", "file", f"malformed DEM '{ref}': {error}")
        return None
    except MemoryError:
        reader.fail("terrain", "file", f"DEM '{ref}' is too large for this machine's memory")
        return None
    if crop is not None:
        try:
            dem = dem_io.crop_dem(dem, crop)
        except ValueError as error:
            reader.fail("terrain", "crop_m", str(error))
            return None
    terrain = dem.terrain
    geo = terrain.geo
    problem = crs_problem(geo.crs) if geo is not None and not geo.geographic and geo.crs != crs else None
    if problem:  # the CRS of a .prj sidecar or of the raster itself
        reader.fail("terrain", "file", f"DEM '{ref}': its CRS: {problem}")
        return None
    problem = _dem_extent_problem(terrain)
    if problem:
        reader.fail("terrain", "file", f"DEM '{ref}': {problem}")
        return None
    size = (terrain.x_bounds_m[1], terrain.y_bounds_m[1])
    digest = hashlib.sha256(b"".join(np.ascontiguousarray(a).tobytes() for a in (terrain.x_m, terrain.y_m, terrain.z_m)))
    config = TerrainConfig(
        kind="dem", ceiling_m=values["ceiling_m"], size_m=size, file=resolved, crop_m=crop,
        grid_sha256=digest.hexdigest(), nodata_filled=dem.nodata_filled, crs=crs,
        nodata=FrozenMapping(dem.filled_summary()) if dem.nodata_filled else None, height_unit=dem.height_unit,
    )
    return terrain, config


METRE_UNITS = ("metre", "meter", "metres", "meters", "m")


def crs_problem(text: str) -> str | None:
    """Why a terrain's CRS cannot be used (None when it can): PROJ cannot build it; it is not a
    horizontal CRS; its horizontal unit is not the metre (EPSG:2263, US survey feet, was read as
    metres). A geographic CRS (degrees) is fine: such grids are reprojected. Vertical units (a
    compound CRS's height, a band's unit) are the DEM readers' concern (docs/geo.md). Without pyproj
    nothing is checked: positions in the CRS need no PROJ, latitude/longitude say they need pyproj."""
    shown = text if len(text) <= 60 else text[:57] + "..."
    try:
        from pyproj import CRS  # noqa: PLC0415 (optional: the geo extra)
        from pyproj.exceptions import CRSError  # noqa: PLC0415
    except ImportError:  # checked when a conversion needs PROJ (which says then that it needs pyproj)
        return None
    try:
        crs = CRS.from_user_input(text)
    except CRSError as error:
        return f"PROJ cannot build the CRS '{shown}' ({' '.join(str(error).split())[:160]})"
    horizontal = crs.sub_crs_list[0] if crs.is_compound and crs.sub_crs_list else crs
    if horizontal.is_geographic:
        return None
    if not horizontal.is_projected:
        return f"'{shown}' is a {horizontal.type_name}, not a horizontal (projected or geographic) CRS"
    units = {axis.unit_name.lower() for axis in horizontal.axis_info[:2]}
    if not units <= set(METRE_UNITS):
        return (f"'{shown}' has its horizontal coordinates in {', '.join(sorted(units))}, not metres; the terrain's "
                "grid and positions are in metres: reproject the DEM to a CRS in metres (a UTM zone, a national grid in metres)")
    return None


def _dem_file_problem(path: Path) -> str | None:
    """Why ``path`` cannot be read as a DEM without waiting forever (not a regular file, or a FIFO
    beside it that its reader would open), or None."""
    if not os.path.exists(path):
        return f"DEM file not found: {path}"
    try:
        regular_file(path, what="a DEM")
    except ConfigError as error:
        return f"{path}: {error.problems[0].split(': ', 1)[-1]}"
    side = side_file_problem(path)
    return f"{path}: {side}" if side else None


def _load_dem_file(path: Path, crs: str | None):
    """The built-in readers for .asc and .npz, rasterio for GDAL rasters and for a geographic .asc."""
    if path.suffix.lower() in RASTER_SUFFIXES:
        return load_raster(path, crs=crs)
    try:
        return dem_io.load_dem(path, crs=crs)
    except dem_io.DegreesGridError:
        if not (rasterio_available() and (crs or path.with_suffix(".prj").is_file())):
            raise
        return load_raster(path, crs=crs or dem_io.prj_sidecar(path))  # a geographic grid with its CRS: reprojected


def _terrain_dict(scenario: Scenario) -> dict[str, Any]:
    terrain, config = scenario.terrain, scenario.terrain_config
    out: dict[str, Any] = {"kind": config.kind if config else type(terrain).__name__, "ceiling_m": scenario.ceiling_m}
    out["size_m"] = [terrain.x_bounds_m[1] - terrain.x_bounds_m[0], terrain.y_bounds_m[1] - terrain.y_bounds_m[0]]
    if isinstance(terrain, GaussianPeaksTerrain):
        keys = ("x_m", "y_m", "h_m", "sx_m", "sy_m")
        out["peaks"] = [dict(zip(keys, map(float, row))) for row in terrain.peaks]
        out["random_peaks"] = _thaw(config.random_peaks) if config and config.random_peaks else None
    elif isinstance(terrain, GridTerrain):
        out.update(
            file=config.file if config else None,
            crop_m=list(config.crop_m) if config and config.crop_m else None,
            grid_sha256=config.grid_sha256 if config else None,
            nodata_filled=config.nodata_filled if config else 0,
            shape=list(terrain.z_m.shape),
            min_height_m=float(terrain.z_m.min()),
        )
        if config and config.nodata:  # only where heights were filled in (other settings, and resume keys, unchanged)
            out["nodata"] = _thaw(config.nodata)
        if config and config.height_unit != "metre":
            out["height_unit"] = config.height_unit
        if config and config.crs:
            out["crs"] = config.crs
        if terrain.geo is not None:  # where the grid is on Earth (absent: a grid in local metres only)
            out["geo"] = _geo_dict(terrain.geo)
    out["max_height_m"] = float(terrain.max_height_m)
    return out


def _geo_dict(geo) -> dict[str, Any]:
    try:
        return geo.to_dict()
    except ValueError as error:  # a projected CRS without pyproj: the CRS and origin still say where
        return {"crs": geo.crs, "origin_crs": list(geo.origin_crs), "transform": list(geo.transform or []) or None,
                "source_crs": geo.source_crs, "origin_lat_deg": None, "origin_lon_deg": None, "note": str(error)}


def _location(geo, start_m, goal_m) -> dict[str, Any]:
    try:
        lon, lat = geo.enu_to_lonlat([start_m[0], goal_m[0]], [start_m[1], goal_m[1]])
    except ValueError as error:
        return {"note": str(error)}
    return {f"{name}_lla": [float(lat[i]), float(lon[i]), float(end[2])]
            for i, (name, end) in enumerate((("start", start_m), ("goal", goal_m)))}


def airspace_ceiling_m(file_ceiling_m: float, limits_mode: str, aircraft_name: str) -> float:
    """The airspace's top: the file's ``ceiling_m``, in aircraft mode capped at the airframe's service
    ceiling less :data:`SERVICE_CEILING_MARGIN_M` (a plan above it asks for climbs the aircraft cannot
    make). Loads (and so validates) the airframe file in every mode: ValueError when it is malformed."""
    table = load_airframe(aircraft_name).envelope_table
    if limits_mode != "aircraft":
        return file_ceiling_m
    return min(file_ceiling_m, table.service_ceiling_m - SERVICE_CEILING_MARGIN_M)


def _airspace_ceiling_m(file_ceiling_m: float, sections: Mapping[str, Any], reader: Reader) -> float:
    limits, aircraft = sections.get("limits"), sections.get("aircraft")
    if limits is None or aircraft is None:
        return file_ceiling_m
    try:
        return airspace_ceiling_m(file_ceiling_m, limits.mode, aircraft.name)
    except ValueError as error:  # a malformed airframe file
        reader.fail("aircraft", "name", str(error))
        return file_ceiling_m


def with_aircraft(scenario: Scenario, name: str) -> Scenario:
    """The scenario flown by the airframe ``name`` (a batch's aircraft, ``fly --aircraft``): its
    ceiling capped for that airframe and the start and goal checked against it (ConfigError)."""
    if name == scenario.aircraft.name:
        return scenario
    file_ceiling_m = scenario.terrain_config.ceiling_m if scenario.terrain_config else scenario.ceiling_m
    try:
        ceiling_m = airspace_ceiling_m(file_ceiling_m, scenario.limits.mode, name)
    except ValueError as error:
        raise ConfigError(f"[aircraft] name: {error}", file=scenario.source, key="aircraft.name") from None
    for section, position in (("start", scenario.start_m), ("goal", scenario.goal_m)):
        if position[2] > ceiling_m:
            raise ConfigError(f"[{section}] position_m: z = {position[2]:g} m is above the ceiling for {name} "
                              f"({ceiling_m:g} m: its service ceiling - {SERVICE_CEILING_MARGIN_M:g} m)",
                              file=scenario.source, key=f"{section}.position_m")
    return scenario.replace(aircraft=dataclasses.replace(scenario.aircraft, name=name), ceiling_m=ceiling_m)


def _endpoint(section: str, values, terrain: Terrain, reader: Reader) -> tuple[tuple[float, float, float], str] | None:
    """The one position of ``[start]`` / ``[goal]`` in ENU metres and the key it was given by."""
    given = [key for key in POSITION_SPEC if values[key] is not None]
    if len(given) != 1:
        reader.fail(section, None, f"give exactly one of {', '.join(POSITION_SPEC)}"
                                   + (f" (got {', '.join(given)})" if given else ""))
        return None
    key = given[0]
    value = values[key]
    if value is INVALID:
        return None
    if key == "position_m":
        return value, key
    geo = getattr(terrain, "geo", None) if terrain is not None else None
    if geo is None:
        if terrain is not None:
            reader.fail(section, key, "needs a geo-referenced terrain (a raster with a CRS, an .asc with a .prj "
                                      "sidecar, or [terrain] crs); this terrain is in local metres only")
        return None
    try:
        return _geo_position(key, value, geo), key
    except ValueError as error:
        reader.fail(section, key, str(error))
        return None


def _geo_position(key: str, value, geo) -> tuple[float, float, float]:
    a, b, alt_m = value
    if key == "position_lla":
        if not (-90.0 <= a <= 90.0 and -180.0 <= b <= 180.0):
            raise ValueError(f"expected [lat_deg, lon_deg, alt_m] with lat in [-90, 90] and lon in [-180, 180], got {list(value)}")
        x, y = geo.lonlat_to_enu(b, a)
    else:
        x, y = geo.crs_to_enu(a, b)
    return float(x), float(y), float(alt_m)


def _check_endpoint(section: str, position, terrain: Terrain, ceiling_m: float, reader: Reader, key: str = "position_m") -> None:
    x, y, z = position
    (x0, x1), (y0, y1) = terrain.x_bounds_m, terrain.y_bounds_m
    if not (x0 <= x <= x1 and y0 <= y <= y1):
        reader.fail(section, key, f"({x:g}, {y:g}) is outside the map x in [{x0:g}, {x1:g}] m, y in [{y0:g}, {y1:g}] m")
        return
    ground = float(terrain.height(x, y))
    if z < ground:
        reader.fail(section, key, f"z = {z:g} m is below the terrain ({ground:.1f} m) at ({x:g}, {y:g})")
    if z > ceiling_m:
        reader.fail(section, key, f"z = {z:g} m is above the ceiling ({ceiling_m:g} m: [terrain] ceiling_m, "
                                           f"in aircraft mode at most the airframe's service ceiling - {SERVICE_CEILING_MARGIN_M:g} m)")


# ----------------------------------------------------------------------------- loading


def _scenario_dir() -> Path:
    return Path(str(resources.files("pipeline.config.scenarios")))


def builtin_names() -> list[str]:
    """Names of the built-in scenarios (files ``pipeline/config/scenarios/*.toml``)."""
    return sorted(p.stem for p in _scenario_dir().glob("*.toml"))


def load_scenario(ref: str | Path) -> Scenario:
    """Load and validate a scenario from a file path or a built-in name; raises ConfigError."""
    path = Path(ref)
    if _names_something(path):  # a FIFO or a device is refused by the reader, not taken for a name
        return _load_file(path, label=str(ref), source=str(path))
    if isinstance(ref, str) and ref in builtin_names():
        return _load_file(_scenario_dir() / f"{ref}.toml", label=f"{ref}.toml", source=f"builtin:{ref}")
    if path.suffix == ".toml" or len(path.parts) > 1:
        raise ConfigError("scenario file not found", file=str(ref))
    hint = registry.did_you_mean(str(ref), builtin_names())
    raise ConfigError(f"'{ref}' is neither a scenario file nor a built-in scenario{hint} (built-ins: {', '.join(builtin_names())})")


def _names_something(path: Path) -> bool:
    """Whether ``path`` exists as anything but a folder (a name the system refuses, too long or with a NUL byte, does not)."""
    return os.path.exists(path) and not os.path.isdir(path)


def read_toml(path: Path, *, label: str) -> dict[str, Any]:
    """A TOML file parsed, within :data:`bounds.MAX_FILE_BYTES` and :data:`bounds.MAX_NESTING`;
    every failure (unreadable, too large, invalid, nested too deeply, out of memory) a ConfigError."""
    raw = read_regular_bytes(path, max_bytes=bounds.MAX_FILE_BYTES, what="a scenario or batch file (a few kB of TOML)")
    try:
        data = tomllib.loads(raw.decode("utf-8"))
    except tomllib.TOMLDecodeError as error:
        raise ConfigError(f"invalid TOML: {error}", file=label) from None
    except ValueError as error:  # an integer of more than 4300 digits: Python's int() refuses it
        raise ConfigError(f"invalid TOML: {' '.join(str(error).split())[:120]}", file=label) from None
    except RecursionError:
        raise ConfigError(f"invalid TOML: nested more than {bounds.MAX_NESTING} levels deep", file=label) from None
    except MemoryError:
        raise ConfigError("the file is too large for this machine's memory", file=label) from None
    except UnicodeDecodeError as error:
        raise ConfigError(f"not UTF-8 text (byte {error.start}): a TOML file is UTF-8", file=label) from None
    depth = nesting_depth(data)
    if depth > bounds.MAX_NESTING:
        raise ConfigError(f"tables and arrays nested {depth} levels deep, more than {bounds.MAX_NESTING}", file=label)
    problem = document_bounds_problem(data, max_nesting=bounds.MAX_NESTING + 1)
    if problem is not None:  # TOML's integers are 64-bit; tomllib returns any size (a float field overflowed: exit 4)
        key, message = problem
        raise ConfigError(f"{key}: {message}" if key else message, file=label, key=key or None)
    return data


def _load_file(path: Path, *, label: str, source: str) -> Scenario:
    data = read_toml(path, label=label)
    try:
        return parse_scenario(data, file=label, base_dir=path.parent, source=source)
    except (MemoryError, RecursionError) as error:  # a bound this module missed: still the file's fault
        raise ConfigError(f"the file asks for more than this machine has ({type(error).__name__})", file=label) from None


def _check_options(section: str, values: Mapping[str, Any] | None, reader: Reader) -> None:
    """``[section] options`` read by the registered planner's or controller's own settings, whenever
    its ``name`` and ``options`` are themselves valid: reported with the file's other problems."""
    if values is None or values["name"] is INVALID or values["options"] is INVALID or not values["options"]:
        return
    read = registry.options_reader(section, values["name"])
    if read is None:
        return
    try:
        read(_thaw(values["options"]) if isinstance(values["options"], FrozenMapping) else dict(values["options"]))
    except SettingsError as error:
        reader.problems.extend(options_problems(error, section))


def _check_reach(sections: Mapping[str, Any], positions: Mapping[str, tuple], ceiling_m: float | None, reader: Reader) -> None:
    """Settings that bound each other: a goal radius inside the trip (the start outside the goal, also
    for the automatic radius: a goal 1 um from the start planned a 0 m path), a clearance below the ceiling."""
    flight, limits = sections.get("flight"), sections.get("limits")
    distance_m = math.dist(positions["start"], positions["goal"]) if len(positions) == 2 else None
    if flight is not None and flight.goal_radius_m > 0 and distance_m is not None:
        if flight.goal_radius_m >= distance_m:
            reader.fail("flight", "goal_radius_m", f"{flight.goal_radius_m:g} m reaches the start: expected less than "
                                                   f"the start-to-goal distance {distance_m:.1f} m")
    elif flight is not None and distance_m is not None and 0.0 < distance_m:
        least_m = _least_automatic_radius_m(sections)
        if least_m is not None and distance_m <= least_m:
            reader.fail("goal", None, f"is {distance_m:.3g} m from [start]: the flight ends within the goal radius, at least "
                                      f"{least_m:.1f} m here (3 controller periods at cruise speed), so start and goal must be "
                                      f"farther apart than that (or set [flight] goal_radius_m)")
    if limits is not None and limits.min_clearance_m is not None and ceiling_m is not None and limits.min_clearance_m >= ceiling_m:
        reader.fail("limits", "min_clearance_m", f"{limits.min_clearance_m:g} m leaves no airspace: expected less than "
                                                 f"the ceiling ({ceiling_m:g} m)")


def _least_automatic_radius_m(sections: Mapping[str, Any]) -> float | None:
    """The smallest automatic goal radius of the scenario's airframe and controller (None if unknown)."""
    aircraft, controller = sections.get("aircraft"), sections.get("controller")
    if aircraft is None or controller is None:
        return None
    try:
        cruise_mps = load_airframe(aircraft.name).envelope.cruise_speed_mps
    except ValueError:  # a malformed airframe file: reported by the ceiling's check
        return None
    return automatic_goal_radius_m(cruise_mps, controller.rate_hz, 0.0)


def parse_scenario(data: Mapping[str, Any], *, file: str, base_dir: Path, source: str) -> Scenario:
    """Validate an already parsed TOML document (``file`` names it in messages).

    Every problem of the file is collected and raised at once in one :class:`ConfigError`.
    """
    reader = Reader()
    known_top = (*TOP_SPEC, *_TOP_TABLES)
    for key in data:
        if key not in known_top:
            reader.fail("", None, f"unknown top-level key '{key}' ({did_you_mean(key, known_top)}known: {', '.join(known_top)})")
    top = reader.table({k: v for k, v in data.items() if k in TOP_SPEC}, TOP_SPEC, "")
    for required in ("terrain", "start", "goal"):
        if required not in data:
            reader.fail("", None, f"missing required table [{required}]")
    built = _read_terrain(data["terrain"], reader, Path(base_dir)) if "terrain" in data else None
    ends = {name: reader.table(data[name], POSITION_SPEC, name) for name in ("start", "goal") if name in data}
    sections, read_values = {}, {}
    for name, (cls, spec) in SECTIONS.items():
        values = read_values[name] = reader.table(data.get(name, {}), spec, name)
        if values is not None and not any(v is INVALID for v in values.values()):
            sections[name] = build(cls, values, spec)
    for section in ("planner", "controller"):  # the registered ones validate their own options now, with the rest
        _check_options(section, read_values[section], reader)
    terrain_built = built[0] if built is not None else None
    resolved = {name: _endpoint(name, v, terrain_built, reader) for name, v in ends.items() if v is not None}
    positions = {name: r[0] for name, r in resolved.items() if r is not None}
    ceiling_m = _airspace_ceiling_m(built[1].ceiling_m, sections, reader) if built is not None else None
    if built is not None:
        for name, position in positions.items():
            _check_endpoint(name, position, built[0], ceiling_m, reader, resolved[name][1])
    if len(positions) == 2 and positions["start"] == positions["goal"]:
        reader.fail("goal", "position_m", "is the same point as [start] position_m")
    _check_reach(sections, positions, ceiling_m, reader)
    if reader.problems:
        raise config_error(file, reader.problems)
    terrain, terrain_config = built
    return Scenario(
        name=top["name"], description=top["description"], source=source, terrain=terrain, ceiling_m=ceiling_m,
        start_m=positions["start"], goal_m=positions["goal"], terrain_config=terrain_config, **sections,
    )
