"""Real elevation grids (DEMs) loaded into :class:`planners.terrain.GridTerrain`.

Three sources, one result (:class:`Dem`):

* **ESRI ASCII grid** (``.asc``), the common DEM exchange format (header keys ``ncols``, ``nrows``,
  ``xllcorner`` | ``xllcenter``, ``yllcorner`` | ``yllcenter``, ``cellsize``, optional
  ``NODATA_value``; the data rows run north to south). The grid must be projected, in metres.
  Reference: ESRI, "Esri ASCII raster format", ArcGIS documentation.
* **``.npz``** with ``z_m`` (n_y, n_x) and the axes ``x_m`` (n_x,), ``y_m`` (n_y,), or the spacing
  ``dx_m``, ``dy_m`` (with the first node ``x0_m``, ``y0_m``, default 0).
* **Package DEMs** shipped by a dependency, by name (``package_dem_names()``): ``jacksboro`` is
  matplotlib's ``sample_data/jacksboro_fault_dem.npz`` (3 arc-second SRTM-like grid of the
  Jacksboro fault, Tennessee, in geographic degrees, elevations in metres).

Conventions, the same for every source (docs/geo.md, "Registration"):

* Nodes sit at cell centres, as GDAL and every GIS place a cell's value ("pixel is area"): a
  grid given with ``xllcorner = X`` and the same grid given with ``xllcenter = X + cellsize / 2``
  are the same grid, and a position given in the file's coordinates lands where the file says.
  The lower-left (south-west) node becomes the ENU origin, so every map is ``[0, sx] x [0, sy]``
  with x east and y north; :attr:`Dem.origin_xy` is that node in the file's coordinates.
* Heights keep the file's vertical datum (normally mean sea level): no shift. z in the scenario is
  therefore altitude above mean sea level, which is what an aircraft model's air density and
  performance depend on; the terrain's lowest point is :attr:`Dem.min_height_m`.
* NODATA cells (and NaN in ``.npz``) are filled with the height of the nearest valid cell
  (Euclidean distance transform, :func:`scipy.ndimage.distance_transform_edt`); the count is
  :attr:`Dem.nodata_filled`.
* An optional crop ``[x0, y0, x1, y1]`` (metres, in the full grid's ENU frame) keeps the nodes
  inside it; the crop's lower-left node then becomes the origin.
* A grid with a coordinate reference system (an ``.asc``'s ``.prj`` sidecar, or ``crs`` given by
  the caller) carries a :class:`planners.georef.GeoReference` in ``terrain.geo``.

The ESRI reader streams the data block in chunks into one preallocated array (no text copy of the
grid: docs/geo.md has the peak memory). Malformed input raises :class:`ValueError` with a message
naming the header key or the value that is wrong (the scenario loader adds the file and key).
"""

from __future__ import annotations

import importlib.util
import math
import zipfile
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
from scipy import ndimage

from planners.georef import GeoReference, flat_earth_reference, metres_per_degree
from planners.terrain import GridTerrain

_ASC_KNOWN = {"ncols", "nrows", "xllcorner", "xllcenter", "yllcorner", "yllcenter", "cellsize", "dx", "dy", "nodata_value"}
# A grid is refused, before a byte of it is decoded, when reading it would take more than MAX_GRID_BYTES:
# its cells x PEAK_BYTES_PER_NODE, the peak memory of the readers per node (measured 2026-12-24 on
# sparse 3000 x 3000 grids, mostly NODATA: a float32 GeoTIFF 36 B, .asc 26 B, .npz 25 B; docs/hardening.md, "Grids").
MAX_GRID_BYTES = 4 * 2**30
PEAK_BYTES_PER_NODE = 40
MAX_NODES = MAX_GRID_BYTES // PEAK_BYTES_PER_NODE  # 107 million nodes, e.g. 10 000 x 10 000
MAX_EXTENT_M = 4.0e7  # the Earth's circumference: a wider grid is a broken header
_CHUNK_BYTES = 1 << 20


class DegreesGridError(ValueError):
    """An ESRI ASCII grid whose cell size is in degrees: the built-in reader needs metres."""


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
    filled_mask: np.ndarray | None = field(default=None, compare=False)  # (n_y, n_x) True where filled in; None: none
    height_unit: str = "metre"  # the unit the source's heights were in (converted to metres)

    @property
    def min_height_m(self) -> float:
        return float(self.terrain.z_m.min())

    def filled_summary(self) -> dict | None:
        """Where heights were filled in: ``count``, ``fraction`` of the nodes and the ENU bounding box
        ``box_m`` ``[x0, y0, x1, y1]`` of the filled nodes; None when none were."""
        return filled_summary(self.filled_mask, self.terrain.x_m, self.terrain.y_m)


def load_dem(path: str | Path, crop_m=None, *, crs: str | None = None) -> Dem:
    """Load a ``.asc`` or ``.npz`` elevation grid, optionally cropped (see the module docstring).

    ``crs`` geo-references a grid in that CRS (projected, metres); an ``.asc``'s ``.prj`` sidecar
    does the same when ``crs`` is not given.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".asc":
        dem = load_esri_ascii(path, crs=crs)
    elif suffix == ".npz":
        dem = load_npz(path, crs=crs)
    else:
        raise ValueError(f"unsupported DEM format '{path.suffix}' (expected .asc or .npz)")
    return crop_dem(dem, crop_m) if crop_m is not None else dem


def load_esri_ascii(path: str | Path, *, crs: str | None = None) -> Dem:
    """Read an ESRI ASCII grid; rows are north to south in the file, south to north in the result."""
    path = Path(path)
    with path.open("rb") as stream:
        header, first_data = _read_asc_header(stream)
        ncols, nrows, dx, dy = _asc_shape(header)
        x_centre0 = _lower_left_centre(header, "x", dx)
        y_centre0 = _lower_left_centre(header, "y", dy)
        nodata = _finite_header(header, "nodata_value") if "nodata_value" in header else None
        values = _read_asc_values(stream, first_data, nrows, ncols).reshape(nrows, ncols)
    invalid = ~np.isfinite(values)
    if nodata is not None:
        invalid |= values == nodata
    mask = np.ascontiguousarray(invalid[::-1])  # file rows run north to south
    z_m, filled = fill_nodata(values[::-1], mask)
    crs = crs or prj_sidecar(path)
    geo = None
    if crs is not None:
        transform = (dx, 0.0, x_centre0 - 0.5 * dx, 0.0, -dy, y_centre0 + (nrows - 0.5) * dy)
        geo = GeoReference(crs, (x_centre0, y_centre0), transform=transform)
    terrain = GridTerrain(x_m=np.arange(ncols) * dx, y_m=np.arange(nrows) * dy, z_m=z_m, geo=geo)
    return Dem(terrain, (x_centre0, y_centre0), (dx, dy), filled, str(path), filled_mask=mask if filled else None)


def load_npz(path: str | Path, *, crs: str | None = None) -> Dem:
    """Read an ``.npz``: ``z_m`` (n_y, n_x) with either the axes ``x_m``, ``y_m`` (strictly increasing)
    or the spacing ``dx_m``, ``dy_m`` (and optionally ``x0_m``, ``y0_m``, the first node; default 0)."""
    path = Path(path)
    if not zipfile.is_zipfile(path):  # np.load would try to unpickle anything else
        raise ValueError("not an .npz archive (expected a zip of x_m, y_m, z_m arrays)")
    _check_npz_headers(path)  # dtypes and shapes from the arrays' headers, before any is decompressed
    try:
        with np.load(path, allow_pickle=False) as archive:
            x, y, z = _npz_axes(archive)
    except (OSError, EOFError, zipfile.BadZipFile) as error:
        raise ValueError(f"not a readable .npz archive ({error})") from None
    if x.ndim != 1 or y.ndim != 1 or len(x) < 2 or len(y) < 2:
        raise ValueError("x_m and y_m must be 1-D with at least two nodes each")
    if z.shape != (len(y), len(x)):
        raise ValueError(f"z_m has shape {z.shape}, expected (len(y_m), len(x_m)) = {(len(y), len(x))}")
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))) or np.any(np.diff(x) <= 0) or np.any(np.diff(y) <= 0):
        raise ValueError("x_m and y_m must be finite and strictly increasing")
    if x[-1] - x[0] > MAX_EXTENT_M or y[-1] - y[0] > MAX_EXTENT_M:
        raise ValueError(f"x_m and y_m must span at most {MAX_EXTENT_M:g} m (the Earth's circumference)")
    mask = ~np.isfinite(z)
    z_m, filled = fill_nodata(z, mask)
    geo = GeoReference(crs, (float(x[0]), float(y[0]))) if crs is not None else None
    terrain = GridTerrain(x_m=x - x[0], y_m=y - y[0], z_m=z_m, geo=geo)
    spacing = (float(np.mean(np.diff(x))), float(np.mean(np.diff(y))))
    return Dem(terrain, (float(x[0]), float(y[0])), spacing, filled, str(path), filled_mask=mask if filled else None)


_NPZ_ARRAYS = ("z_m", "x_m", "y_m", "dx_m", "dy_m", "x0_m", "y0_m")


def _npy_header(archive: zipfile.ZipFile, member: str) -> tuple[tuple[int, ...], np.dtype]:
    """Shape and dtype of an ``.npy`` member, read from its header (a few hundred bytes) alone."""
    from numpy.lib import format as npy_format  # noqa: PLC0415

    with archive.open(member) as stream:
        version = npy_format.read_magic(stream)
        if version == (1, 0):
            shape, _, dtype = npy_format.read_array_header_1_0(stream)
        elif version == (2, 0):
            shape, _, dtype = npy_format.read_array_header_2_0(stream)
        else:  # 3.0: UTF-8 field names, i.e. a structured array
            raise ValueError(f"array {member[:-4]}: .npy format {version[0]}.{version[1]}; expected an array of plain numbers")
    return tuple(int(n) for n in shape), dtype


def _check_npz_headers(path: Path) -> None:
    """ValueError unless the grid's arrays hold plain real numbers (no structured, complex, object or
    string dtype) and the grid is within :func:`check_grid_size`, judged from their headers: a zip
    bomb (a small file that decompresses to gigabytes) is refused before it is decompressed."""
    try:
        with zipfile.ZipFile(path) as archive:
            members = {name[:-4]: name for name in archive.namelist() if name.endswith(".npy")}
            headers = {key: _npy_header(archive, members[key]) for key in _NPZ_ARRAYS if key in members}
    except (OSError, EOFError, zipfile.BadZipFile, NotImplementedError, RuntimeError) as error:
        raise ValueError(f"not a readable .npz archive ({error})") from None
    for key, (shape, dtype) in headers.items():
        if dtype.names is not None or dtype.subdtype is not None or dtype.kind not in "iuf":
            raise ValueError(f"array {key} has dtype {dtype}; expected plain real numbers (integers or floats)")
        if key == "z_m" and len(shape) == 2:
            check_grid_size(shape[1], shape[0], "array z_m")
        elif len(shape) > 2 or math.prod(shape) > MAX_NODES:
            raise ValueError(f"array {key} has shape {shape}; expected at most 2 dimensions and {MAX_NODES} values")
    z_shape = headers.get("z_m", ((),))[0]
    axes = tuple(headers[key][0] for key in ("y_m", "x_m") if key in headers)
    if len(z_shape) == 2 and len(axes) == 2 and axes != ((z_shape[0],), (z_shape[1],)):
        raise ValueError(f"z_m has shape {z_shape}, expected (len(y_m), len(x_m)) = {(axes[0][:1] or (0,))[0], (axes[1][:1] or (0,))[0]}")


def _npz_axes(archive) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    if "z_m" not in archive.files:
        raise ValueError(f"missing array z_m (has: {', '.join(archive.files) or 'none'})")
    z = np.asarray(archive["z_m"], dtype=float)
    if "x_m" in archive.files or "y_m" in archive.files or "dx_m" not in archive.files:
        missing = [k for k in ("x_m", "y_m") if k not in archive.files]
        if missing:
            raise ValueError(f"missing array(s) {', '.join(missing)} (or give dx_m, dy_m) "
                             f"(has: {', '.join(archive.files)})")
        return np.asarray(archive["x_m"], dtype=float), np.asarray(archive["y_m"], dtype=float), z
    if "dy_m" not in archive.files or z.ndim != 2:
        raise ValueError("dx_m needs dy_m and a 2-D z_m")
    spacing = {}
    for key in ("dx_m", "dy_m", "x0_m", "y0_m"):
        value = np.asarray(archive[key], dtype=float) if key in archive.files else np.array(0.0)
        if value.size != 1 or not np.isfinite(value).all() or (key.startswith("d") and not value > 0):
            raise ValueError(f"{key} must be one finite number" + (" > 0" if key.startswith("d") else ""))
        spacing[key] = float(value)
    ny, nx = z.shape
    x = spacing["x0_m"] + spacing["dx_m"] * np.arange(nx)
    return x, spacing["y0_m"] + spacing["dy_m"] * np.arange(ny), z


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
    centre_lat_deg = 0.5 * (south_deg + north_deg)
    m_per_deg_east, m_per_deg_north = metres_per_degree(centre_lat_deg)
    dx_m, dy_m = dx_deg * m_per_deg_east, dy_deg * m_per_deg_north
    # The extent spans whole cells (403 * dx = xmax - xmin): nodes are at cell centres.
    origin = (lon_west + 0.5 * dx_deg, south_deg + 0.5 * dy_deg)
    geo = replace(flat_earth_reference(*origin, centre_lat_deg),
                  transform=(dx_deg, 0.0, lon_west, 0.0, -dy_deg, north_deg))
    terrain = GridTerrain(x_m=np.arange(ncols) * dx_m, y_m=np.arange(nrows) * dy_m, z_m=elevation, geo=geo)
    return Dem(terrain, origin, (dx_m, dy_m), 0, "matplotlib:sample_data/jacksboro_fault_dem.npz", geo.units_per_m)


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
    geo = t.geo.shifted(float(x[0]), float(y[0])) if t.geo is not None else None
    cropped = GridTerrain(x_m=x - x[0], y_m=y - y[0], z_m=t.z_m[np.ix_(keep_y, keep_x)], geo=geo)
    origin = (
        dem.origin_xy[0] + float(x[0]) * dem.source_units_per_m[0],
        dem.origin_xy[1] + float(y[0]) * dem.source_units_per_m[1],
    )
    mask = dem.filled_mask[np.ix_(keep_y, keep_x)] if dem.filled_mask is not None else None
    filled = int(mask.sum()) if mask is not None else 0  # the filled nodes the crop keeps
    return replace(dem, terrain=cropped, origin_xy=origin, nodata_filled=filled,
                   filled_mask=mask if filled else None)


def _read_asc_header(stream) -> tuple[dict[str, float], bytes]:
    """Header (lower-case key -> number) and the first data line (bytes)."""
    header: dict[str, float] = {}
    for line_no, raw in enumerate(stream, start=1):
        try:
            parts = raw.decode("ascii").split()
        except UnicodeDecodeError:
            raise ValueError(f"not an ASCII grid (non-ASCII byte on line {line_no})") from None
        if not parts:
            continue
        if _is_number(parts[0]):
            return header, raw
        key = parts[0].lower()
        if key not in _ASC_KNOWN:
            raise ValueError(f"line {line_no}: unknown header key '{parts[0]}'")
        if len(parts) != 2 or not _is_number(parts[1]):
            raise ValueError(f"line {line_no}: header key '{parts[0]}' needs one number, got '{raw.decode().strip()}'")
        if key in header:
            raise ValueError(f"line {line_no}: header key '{parts[0]}' given twice")
        header[key] = float(parts[1])
    return header, b""


def _asc_shape(header: dict[str, float]) -> tuple[int, int, float, float]:
    """``ncols, nrows, dx, dy`` from a validated header (``cellsize`` or the GDAL ``dx``/``dy`` form)."""
    missing = [k for k in ("ncols", "nrows") if k not in header]
    if "cellsize" not in header and not ("dx" in header and "dy" in header):
        missing.append("cellsize (or dx and dy)")
    for axis in ("x", "y"):
        if f"{axis}llcorner" not in header and f"{axis}llcenter" not in header:
            missing.append(f"{axis}llcorner or {axis}llcenter")
    if missing:
        raise ValueError(f"header is missing {', '.join(missing)}")
    if "cellsize" in header and ("dx" in header or "dy" in header):
        raise ValueError("header has both cellsize and dx/dy (give one form)")
    ncols, nrows = _positive_int(header, "ncols"), _positive_int(header, "nrows")
    if ncols < 2 or nrows < 2:
        raise ValueError(f"grid must be at least 2 x 2 nodes, got ncols={ncols}, nrows={nrows}")
    check_grid_size(ncols, nrows, "header key 'ncols' x 'nrows'")
    keys = ("cellsize", "cellsize") if "cellsize" in header else ("dx", "dy")
    sizes = [_cell_size(header, key, n) for key, n in zip(keys, (ncols, nrows))]
    return ncols, nrows, sizes[0], sizes[1]


def check_grid_size(ncols: int, nrows: int, what: str) -> None:
    """ValueError, before anything is read, when a grid of ``ncols x nrows`` nodes would take more
    than :data:`MAX_GRID_BYTES` to read (what it decodes to, not its file size: a sparse GeoTIFF of
    24 kB holds 14000 x 14000 cells)."""
    nodes = int(ncols) * int(nrows)
    if nodes > MAX_NODES:
        raise ValueError(f"{what} = {ncols} x {nrows} = {nodes} nodes is more than {MAX_NODES}: reading it would take about "
                         f"{nodes * PEAK_BYTES_PER_NODE / 2**30:.1f} GiB ({PEAK_BYTES_PER_NODE} B per node; at most "
                         f"{MAX_GRID_BYTES / 2**30:g} GiB); crop the grid with a GIS first")


def _cell_size(header: dict[str, float], key: str, count: int) -> float:
    size = header[key]
    if not math.isfinite(size) or size <= 0:
        raise ValueError(f"header key '{key}' must be a positive number of metres, got {size:g}")
    if size < 0.01:
        raise DegreesGridError(f"header key '{key}' {size:g} looks like degrees; the built-in reader needs a "
                               "projected grid in metres (a geographic grid with its CRS, a .prj sidecar or "
                               "[terrain] crs, is reprojected through rasterio, the geo extra)")
    if size * count > MAX_EXTENT_M:
        raise ValueError(f"header key '{key}' {size:g} m makes the grid {size * count:g} m wide, more than the "
                         f"Earth's circumference ({MAX_EXTENT_M:g} m)")
    return size


def _finite_header(header: dict[str, float], key: str) -> float:
    value = header[key]
    if not math.isfinite(value):
        raise ValueError(f"header key '{key}' must be a finite number, got {value:g}")
    return value


def _read_asc_values(stream, first: bytes, nrows: int, ncols: int) -> np.ndarray:
    """``nrows * ncols`` numbers streamed in chunks into one array: never a text copy of the whole grid."""
    count = nrows * ncols
    expected = f"expected nrows x ncols = {nrows} x {ncols} = {count} values"
    out = np.empty(count)
    filled, tail = 0, first
    while True:
        chunk = stream.read(_CHUNK_BYTES)
        block = tail + chunk
        if chunk:  # keep a token cut at the chunk's end for the next round
            cut = max(block.rfind(b" "), block.rfind(b"\n"), block.rfind(b"\t"), block.rfind(b"\r"))
            block, tail = (block[:cut], block[cut:]) if cut >= 0 else (b"", block)
        tokens = block.split()
        if filled + len(tokens) > count:
            raise ValueError(f"{expected}, found more")
        if tokens:
            out[filled:filled + len(tokens)] = _numbers(tokens)
            filled += len(tokens)
        if not chunk:
            break
    if filled != count:
        raise ValueError(f"{expected}, found {filled}")
    return out


def _numbers(tokens: list[bytes]) -> np.ndarray:
    try:
        return np.array(tokens).astype(float)
    except ValueError:
        bad = next(t for t in tokens if not _is_number(t))
        raise ValueError(f"grid value '{bad.decode('ascii', 'replace')}' is not a number") from None


def prj_sidecar(path: Path) -> str | None:
    """The CRS (WKT) of an ``.asc``'s ``.prj`` sidecar, as GDAL writes it; None without one."""
    prj = path.with_suffix(".prj")
    if not prj.is_file():
        return None
    text = prj.read_text(encoding="utf-8", errors="replace").strip()
    return text or None


def _lower_left_centre(header: dict[str, float], axis: str, cell: float) -> float:
    corner, centre = header.get(f"{axis}llcorner"), header.get(f"{axis}llcenter")
    if corner is not None and centre is not None:
        raise ValueError(f"header has both {axis}llcorner and {axis}llcenter")
    key = f"{axis}llcenter" if centre is not None else f"{axis}llcorner"
    value = _finite_header(header, key)
    return value if centre is not None else value + 0.5 * cell


def _positive_int(header: dict[str, float], key: str) -> int:
    value = header[key]
    if not math.isfinite(value) or value != int(value) or value <= 0:
        raise ValueError(f"header key '{key}' must be a positive integer, got {value:g}")
    return int(value)


def _is_number(token) -> bool:
    try:
        float(token)
    except ValueError:
        return False
    return True


def filled_summary(mask: np.ndarray | None, x_m: np.ndarray, y_m: np.ndarray) -> dict | None:
    """``count``, ``fraction`` and ENU bounding box ``box_m`` ``[x0, y0, x1, y1]`` of the True nodes of
    ``mask`` (n_y, n_x) on the axes ``x_m``, ``y_m``; None when there are none."""
    if mask is None or not mask.any():
        return None
    columns, rows = np.flatnonzero(mask.any(axis=0)), np.flatnonzero(mask.any(axis=1))
    return {"count": int(mask.sum()), "fraction": float(mask.mean()),
            "box_m": [float(x_m[columns[0]]), float(y_m[rows[0]]), float(x_m[columns[-1]]), float(y_m[rows[-1]])]}


def fill_nodata(z: np.ndarray, invalid: np.ndarray) -> tuple[np.ndarray, int]:
    """Replace invalid cells with the nearest valid cell's height; returns the grid and the count."""
    count = int(invalid.sum())
    if count == 0:
        return z, 0
    if count == invalid.size:
        raise ValueError("every grid value is NODATA")
    iy, ix = ndimage.distance_transform_edt(invalid, return_distances=False, return_indices=True)
    return z[iy, ix], count
