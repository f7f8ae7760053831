"""Real elevation grids (DEMs) loaded into :class:`planners.terrain.GridTerrain`.

Three sources, one result (:class:`Dem`):

* **ESRI ASCII grid** (``.asc``), the common DEM exchange format (header keys ``ncols``, ``nrows``,
  ``xllcorner`` | ``xllcenter``, ``yllcorner`` | ``yllcenter``, ``cellsize``, optional
  ``NODATA_value``; the data rows run north to south). The grid must be projected, in metres.
  Reference: ESRI, "Esri ASCII raster format", ArcGIS documentation.
* **``.npz``** with ``x_m`` (n_x,), ``y_m`` (n_y,) and ``z_m`` (n_y, n_x).
* **Package DEMs** shipped by a dependency, by name (``package_dem_names()``): ``jacksboro`` is
  matplotlib's ``sample_data/jacksboro_fault_dem.npz`` (3 arc-second SRTM-like grid of the
  Jacksboro fault, Tennessee, in geographic degrees, elevations in metres).

Conventions, the same for every source:

* Nodes sit at cell centres. The lower-left (south-west) node becomes the ENU origin, so every map
  is ``[0, sx] x [0, sy]`` with x east and y north. ``xllcorner`` and ``xllcenter`` differ only in
  where that node is in the file's coordinates, which :attr:`Dem.origin_xy` records.
* Heights keep the file's vertical datum (normally mean sea level): no shift. z in the scenario is
  therefore altitude above mean sea level, which is what an aircraft model's air density and
  performance depend on; the terrain's lowest point is :attr:`Dem.min_height_m`.
* NODATA cells (and NaN in ``.npz``) are filled with the height of the nearest valid cell
  (Euclidean distance transform, :func:`scipy.ndimage.distance_transform_edt`); the count is
  :attr:`Dem.nodata_filled`.
* An optional crop ``[x0, y0, x1, y1]`` (metres, in the full grid's ENU frame) keeps the nodes
  inside it; the crop's lower-left node then becomes the origin.

Malformed input raises :class:`ValueError` with a message saying what is wrong (the scenario
loader adds the file and key).
"""

from __future__ import annotations

import importlib.util
import math
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy import ndimage

from planners.terrain import GridTerrain

# WGS 84 ellipsoid, for the local flat-earth scale of geographic grids.
_WGS84_A_M = 6378137.0
_WGS84_E2 = 6.69437999014e-3

_ASC_REQUIRED = ("ncols", "nrows", "cellsize")
_ASC_KNOWN = {"ncols", "nrows", "xllcorner", "xllcenter", "yllcorner", "yllcenter", "cellsize", "nodata_value"}


@dataclass(frozen=True)
class Dem:
    """A loaded elevation grid and where it came from.

    ``origin_xy`` is the position of the local ENU origin in the source's horizontal coordinates
    (projected units for ``.asc``, ``(lon_deg, lat_deg)`` for geographic package DEMs).
    """

    terrain: GridTerrain
    origin_xy: tuple[float, float]
    cell_size_m: tuple[float, float]  # node spacing along x (east) and y (north)
    nodata_filled: int
    source: str
    source_units_per_m: tuple[float, float] = (1.0, 1.0)  # source coordinate units per ENU metre

    @property
    def min_height_m(self) -> float:
        return float(self.terrain.z_m.min())


def load_dem(path: str | Path, crop_m=None) -> Dem:
    """Load a ``.asc`` or ``.npz`` elevation grid, optionally cropped (see the module docstring)."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".asc":
        dem = load_esri_ascii(path)
    elif suffix == ".npz":
        dem = load_npz(path)
    else:
        raise ValueError(f"unsupported DEM format '{path.suffix}' (expected .asc or .npz)")
    return crop_dem(dem, crop_m) if crop_m is not None else dem


def load_esri_ascii(path: str | Path) -> Dem:
    """Read an ESRI ASCII grid; rows are north to south in the file, south to north in the result."""
    path = Path(path)
    try:
        text = path.read_text(encoding="ascii", errors="strict")
    except UnicodeDecodeError as error:
        raise ValueError(f"not an ASCII grid (non-ASCII byte at offset {error.start})") from None
    header, data_tokens = _split_asc(text)
    ncols, nrows = _positive_int(header, "ncols"), _positive_int(header, "nrows")
    if ncols < 2 or nrows < 2:
        raise ValueError(f"grid must be at least 2 x 2 nodes, got ncols={ncols}, nrows={nrows}")
    cellsize = header["cellsize"]
    if not math.isfinite(cellsize) or cellsize <= 0:
        raise ValueError(f"cellsize must be a positive number of metres, got {cellsize:g}")
    if cellsize < 0.01:
        raise ValueError(f"cellsize {cellsize:g} looks like degrees; a projected grid in metres is required")
    x_centre0 = _lower_left_centre(header, "x", cellsize)
    y_centre0 = _lower_left_centre(header, "y", cellsize)
    if len(data_tokens) != ncols * nrows:
        raise ValueError(f"expected nrows x ncols = {nrows} x {ncols} = {nrows * ncols} values, found {len(data_tokens)}")
    try:
        values = np.array(data_tokens, dtype=float).reshape(nrows, ncols)
    except ValueError:
        bad = next(t for t in data_tokens if not _is_number(t))
        raise ValueError(f"grid value '{bad}' is not a number") from None
    invalid = ~np.isfinite(values)
    if "nodata_value" in header:
        invalid |= values == header["nodata_value"]
    z_m, filled = _fill_nodata(values[::-1], invalid[::-1])  # file rows run north to south
    terrain = GridTerrain(x_m=np.arange(ncols) * cellsize, y_m=np.arange(nrows) * cellsize, z_m=z_m)
    return Dem(terrain, (x_centre0, y_centre0), (cellsize, cellsize), filled, str(path))


def load_npz(path: str | Path) -> Dem:
    """Read an ``.npz`` with ``x_m``, ``y_m`` (strictly increasing) and ``z_m`` (n_y, n_x)."""
    path = Path(path)
    if not zipfile.is_zipfile(path):  # np.load would try to unpickle anything else
        raise ValueError("not an .npz archive (expected a zip of x_m, y_m, z_m arrays)")
    try:
        with np.load(path, allow_pickle=False) as archive:
            missing = [k for k in ("x_m", "y_m", "z_m") if k not in archive.files]
            if missing:
                raise ValueError(f"missing array(s) {', '.join(missing)} (has: {', '.join(archive.files) or 'none'})")
            x, y, z = (np.asarray(archive[k], dtype=float) for k in ("x_m", "y_m", "z_m"))
    except (OSError, EOFError, zipfile.BadZipFile) as error:
        raise ValueError(f"not a readable .npz archive ({error})") from None
    if x.ndim != 1 or y.ndim != 1 or len(x) < 2 or len(y) < 2:
        raise ValueError("x_m and y_m must be 1-D with at least two nodes each")
    if z.shape != (len(y), len(x)):
        raise ValueError(f"z_m has shape {z.shape}, expected (len(y_m), len(x_m)) = {(len(y), len(x))}")
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))) or np.any(np.diff(x) <= 0) or np.any(np.diff(y) <= 0):
        raise ValueError("x_m and y_m must be finite and strictly increasing")
    z_m, filled = _fill_nodata(z, ~np.isfinite(z))
    terrain = GridTerrain(x_m=x - x[0], y_m=y - y[0], z_m=z_m)
    spacing = (float(np.mean(np.diff(x))), float(np.mean(np.diff(y))))
    return Dem(terrain, (float(x[0]), float(y[0])), spacing, filled, str(path))


def package_dem_names() -> list[str]:
    """Names accepted by :func:`load_package_dem` (``file = "package:<name>"`` in a scenario)."""
    return sorted(_PACKAGE_DEMS)


def load_package_dem(name: str, crop_m=None) -> Dem:
    """Load a DEM shipped by one of the project's dependencies, optionally cropped."""
    if name not in _PACKAGE_DEMS:
        raise ValueError(f"unknown package DEM '{name}' (known: {', '.join(package_dem_names())})")
    dem = _PACKAGE_DEMS[name]()
    return crop_dem(dem, crop_m) if crop_m is not None else dem


def _matplotlib_sample_data(name: str) -> Path:
    """A file of matplotlib's ``mpl-data/sample_data``, found without importing matplotlib (slow to
    import, and only the plotting layer imports it)."""
    spec = importlib.util.find_spec("matplotlib")
    if spec is None or not spec.submodule_search_locations:
        raise ValueError("matplotlib is not installed: its sample DEM is not available")
    path = Path(spec.submodule_search_locations[0]) / "mpl-data" / "sample_data" / name
    if not path.is_file():
        raise ValueError(f"matplotlib's sample data file {name} is missing from {path.parent}")
    return path


def load_jacksboro() -> Dem:
    """matplotlib's Jacksboro fault DEM (Tennessee), converted to metres on a local flat earth.

    The file holds ``elevation`` (344, 403) int16 in metres (236-1076 m: the Tennessee valley and
    the Cumberland Mountains), cell sizes ``dx``, ``dy`` in degrees and the extent ``xmin``,
    ``xmax`` (longitude) and ``ymin``, ``ymax`` (latitude). Its ``ymin`` (36.73 deg) is larger than
    its ``ymax`` (36.45 deg): the keys name the first and last row, and the first row is the
    northern edge (matplotlib's own examples draw row 0 at the top, ``linspace(ymin, ymax,
    nrows)``). Degrees become metres with the WGS 84 radii of curvature at the centre latitude.
    """
    with np.load(_matplotlib_sample_data("jacksboro_fault_dem.npz")) as archive:
        elevation = np.asarray(archive["elevation"], dtype=float)
        dx_deg, dy_deg = float(archive["dx"]), float(archive["dy"])
        lon_west = float(archive["xmin"])
        lat_first_row, lat_last_row = float(archive["ymin"]), float(archive["ymax"])
    south_deg, north_deg = min(lat_first_row, lat_last_row), max(lat_first_row, lat_last_row)
    if lat_first_row > lat_last_row:  # first row is north: flip so rows run south to north
        elevation = elevation[::-1]
    nrows, ncols = elevation.shape
    m_per_deg_east, m_per_deg_north = _metres_per_degree(0.5 * (south_deg + north_deg))
    dx_m, dy_m = dx_deg * m_per_deg_east, dy_deg * m_per_deg_north
    terrain = GridTerrain(x_m=np.arange(ncols) * dx_m, y_m=np.arange(nrows) * dy_m, z_m=elevation)
    # The extent spans whole cells (403 * dx = xmax - xmin): nodes are at cell centres.
    origin = (lon_west + 0.5 * dx_deg, south_deg + 0.5 * dy_deg)
    units_per_m = (1.0 / m_per_deg_east, 1.0 / m_per_deg_north)
    return Dem(terrain, origin, (dx_m, dy_m), 0, "matplotlib:sample_data/jacksboro_fault_dem.npz", units_per_m)


_PACKAGE_DEMS = {"jacksboro": load_jacksboro}


def crop_dem(dem: Dem, crop_m) -> Dem:
    """Keep the nodes inside ``[x0, y0, x1, y1]`` (ENU metres); the crop's lower-left node becomes the origin."""
    x0, y0, x1, y1 = (float(v) for v in crop_m)
    if not (x0 < x1 and y0 < y1):
        raise ValueError(f"crop [x0, y0, x1, y1] = {list(crop_m)} needs x0 < x1 and y0 < y1")
    t = dem.terrain
    keep_x = (t.x_m >= x0) & (t.x_m <= x1)
    keep_y = (t.y_m >= y0) & (t.y_m <= y1)
    if keep_x.sum() < 2 or keep_y.sum() < 2:
        raise ValueError(
            f"crop {list(crop_m)} keeps fewer than 2 x 2 nodes of the grid "
            f"[0, {t.x_bounds_m[1]:g}] x [0, {t.y_bounds_m[1]:g}] m"
        )
    x, y = t.x_m[keep_x], t.y_m[keep_y]
    cropped = GridTerrain(x_m=x - x[0], y_m=y - y[0], z_m=t.z_m[np.ix_(keep_y, keep_x)])
    origin = (
        dem.origin_xy[0] + float(x[0]) * dem.source_units_per_m[0],
        dem.origin_xy[1] + float(y[0]) * dem.source_units_per_m[1],
    )
    return Dem(cropped, origin, dem.cell_size_m, dem.nodata_filled, dem.source, dem.source_units_per_m)


def _metres_per_degree(lat_deg: float) -> tuple[float, float]:
    """Metres per degree of longitude (east) and latitude (north) at ``lat_deg`` on WGS 84."""
    s2 = math.sin(math.radians(lat_deg)) ** 2
    meridional = _WGS84_A_M * (1 - _WGS84_E2) / (1 - _WGS84_E2 * s2) ** 1.5
    normal = _WGS84_A_M / math.sqrt(1 - _WGS84_E2 * s2)
    to_m = math.pi / 180.0
    return normal * math.cos(math.radians(lat_deg)) * to_m, meridional * to_m


def _split_asc(text: str) -> tuple[dict[str, float], list[str]]:
    """Header (lower-case key -> number) and the remaining value tokens."""
    lines = text.splitlines()
    header: dict[str, float] = {}
    line_no = 0
    for line_no, line in enumerate(lines):
        parts = line.split()
        if not parts:
            continue
        if _is_number(parts[0]):
            break
        key = parts[0].lower()
        if key not in _ASC_KNOWN:
            raise ValueError(f"line {line_no + 1}: unknown header key '{parts[0]}'")
        if len(parts) != 2 or not _is_number(parts[1]):
            raise ValueError(f"line {line_no + 1}: header key '{parts[0]}' needs one number, got '{line.strip()}'")
        if key in header:
            raise ValueError(f"line {line_no + 1}: header key '{parts[0]}' given twice")
        header[key] = float(parts[1])
    else:
        line_no = len(lines)
    missing = [k for k in _ASC_REQUIRED if k not in header]
    for axis in ("x", "y"):
        if f"{axis}llcorner" not in header and f"{axis}llcenter" not in header:
            missing.append(f"{axis}llcorner or {axis}llcenter")
    if missing:
        raise ValueError(f"header is missing {', '.join(missing)}")
    tokens = " ".join(lines[line_no:]).split()
    return header, tokens


def _lower_left_centre(header: dict[str, float], axis: str, cellsize: float) -> float:
    corner, centre = header.get(f"{axis}llcorner"), header.get(f"{axis}llcenter")
    if corner is not None and centre is not None:
        raise ValueError(f"header has both {axis}llcorner and {axis}llcenter")
    return centre if centre is not None else corner + 0.5 * cellsize


def _positive_int(header: dict[str, float], key: str) -> int:
    value = header[key]
    if value != int(value) or value <= 0:
        raise ValueError(f"{key} must be a positive integer, got {value:g}")
    return int(value)


def _is_number(token: str) -> bool:
    try:
        float(token)
    except ValueError:
        return False
    return True


def _fill_nodata(z: np.ndarray, invalid: np.ndarray) -> tuple[np.ndarray, int]:
    """Replace invalid cells with the nearest valid cell's height; returns the grid and the count."""
    count = int(invalid.sum())
    if count == 0:
        return z, 0
    if count == invalid.size:
        raise ValueError("every grid value is NODATA")
    _, (iy, ix) = ndimage.distance_transform_edt(invalid, return_indices=True)
    return z[iy, ix], count
