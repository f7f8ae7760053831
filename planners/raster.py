"""Any single-band GDAL raster (GeoTIFF, ...) as a geo-referenced :class:`planners.dem.Dem`, through rasterio.

rasterio and pyproj (the ``geo`` extra) are imported only here, when a raster is read.

* A north-up raster in a projected CRS in metres (UTM, a national grid) is used on its own grid:
  ENU is the CRS shifted to the lower-left cell's centre (the registration of :mod:`planners.dem`:
  nodes at cell centres, where GDAL puts a cell's value).
* A raster in a geographic CRS (degrees: SRTM, Copernicus DEM tiles) or with a rotated transform is
  reprojected onto a local transverse Mercator grid centred on the raster (WGS 84, scale 1;
  :func:`planners.georef.local_transverse_mercator`), square cells of the source's finer cell size
  in metres (no axis is thinned), bilinearly: target nodes mapped into the source through pyproj
  on a lattice and bilinearly between its nodes (within 2e-4 pixel of the exact mapping, at GDAL's
  speed: docs/geo.md compares it with :func:`rasterio.warp.reproject`, which is offset by up to
  0.009 pixel and, at the mean cell size, averages).
* Heights: band 1's unit (GDAL's ``units``) or the vertical CRS's unit, metres or feet (international
  or US survey), converted to metres; another unit, or the two disagreeing, is refused.

NODATA cells are filled as the other readers fill them (the filled nodes are kept in
:attr:`planners.dem.Dem.filled_mask`). The CRS, the source transform and (after a reprojection) the
source CRS are kept in ``terrain.geo``. Reference: rasterio documentation, "Reprojection"
(https://rasterio.readthedocs.io/en/stable/topics/reproject.html).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from planners.dem import MAX_EXTENT_M, Dem, check_grid_size, fill_nodata
from planners.georef import (
    WGS84_LONLAT,
    GeoReference,
    crs_transformer,
    local_transverse_mercator,
    metres_per_degree,
    vertical_unit,
)
from planners.terrain import GridTerrain

# Height units a band may name (GDAL's band unit type, lower case), as metres per unit.
METRES = ("", "m", "metre", "meter", "metres", "meters")
FEET = ("ft", "foot", "feet", "international foot")
US_SURVEY_FEET = ("us survey foot", "us survey feet", "us-ft", "ftus", "us_survey_foot", "survey foot", "foot_us")
US_SURVEY_FOOT_M = 1200.0 / 3937.0
LATTICE_STEP = 16  # a reprojection maps every 16th node exactly, the others bilinearly in between
HEIGHT_UNITS = {**dict.fromkeys(METRES, ("metre", 1.0)), **dict.fromkeys(FEET, ("foot", 0.3048)),
                **dict.fromkeys(US_SURVEY_FEET, ("US survey foot", US_SURVEY_FOOT_M))}

RASTER_SUFFIXES = (".tif", ".tiff", ".img", ".vrt", ".dem", ".hgt", ".bil", ".flt", ".nc", ".grd")


def rasterio_available() -> bool:
    """Whether rasterio and pyproj can be imported (the ``geo`` extra)."""
    try:
        import pyproj  # noqa: F401, PLC0415
        import rasterio  # noqa: F401, PLC0415
    except ImportError:
        return False
    return True


def load_raster(path: str | Path, *, crs: str | None = None) -> Dem:
    """Read band 1 of a GDAL raster; ``crs`` stands in for a file without one. Raises ValueError."""
    if not rasterio_available():
        raise ValueError("reading a GDAL raster needs rasterio and pyproj (pip install 'flightworthy[geo]')")
    import rasterio  # noqa: PLC0415
    from rasterio.crs import CRS  # noqa: PLC0415
    from rasterio.errors import CRSError, RasterioError, RasterioIOError  # noqa: PLC0415

    path = Path(path)
    try:
        with rasterio.open(path) as source:
            source_crs = source.crs or (CRS.from_user_input(crs) if crs else None)
            if source_crs is None:
                raise ValueError("the raster has no CRS: give [terrain] crs")
            if source.width < 2 or source.height < 2:
                raise ValueError(f"raster is {source.width} x {source.height} cells (expected at least 2 x 2)")
            check_grid_size(source.width, source.height, "the raster")  # what it decodes to, before reading
            unit, metres_per_unit = height_unit(source, source_crs)
            transform = source_transform = source.transform
            rotated = transform.b != 0.0 or transform.d != 0.0 or transform.e > 0.0
            if source_crs.is_geographic or rotated:
                heights, invalid, transform, grid_crs = _reprojected(source, source_crs)
                reprojected_from = source_crs.to_string()
            else:
                heights, invalid = _band(source)
                grid_crs = source_crs.to_wkt()
                reprojected_from = None
                _check_metres(source_crs)
    except RasterioIOError as error:
        raise ValueError(f"not a readable raster ({error})") from None
    except (CRSError, RasterioError) as error:
        raise ValueError(f"raster error: {error}") from None
    if metres_per_unit != 1.0:
        heights = heights * metres_per_unit
    return _as_dem(path, heights, invalid, transform, grid_crs, source_transform, reprojected_from, unit)


def height_unit(source, crs) -> tuple[str, float]:
    """The unit of band 1's heights and metres per unit: the band's unit (GDAL's ``units``), else the
    vertical CRS's, else metres. ValueError for a unit that is not metres or feet, or for a band unit
    and a vertical CRS that disagree."""
    named = ((source.units[0] if source.units else None) or "").strip()
    band = HEIGHT_UNITS.get(named.lower())
    if band is None:
        raise ValueError(f"band 1's unit is '{named}': heights must be in metres or feet "
                         "(international or US survey); convert the raster or set its unit")
    vertical = vertical_unit(crs.to_wkt())
    if vertical is None:
        return band
    if not any(abs(vertical[1] - metres) < 1e-12 for _, metres in HEIGHT_UNITS.values()):
        raise ValueError(f"the vertical CRS's unit is '{vertical[0]}': heights must be in metres or feet "
                         "(international or US survey)")
    if named and abs(vertical[1] - band[1]) > 1e-12:
        raise ValueError(f"band 1's unit '{named}' and the vertical CRS's unit '{vertical[0]}' disagree: "
                         "which one the heights are in is ambiguous")
    return vertical


def _band(source) -> tuple[np.ndarray, np.ndarray]:
    """Band 1 as float heights and its invalid mask (NODATA, NaN, inf)."""
    masked = source.read(1, masked=True).astype(float)
    heights = np.asarray(masked.filled(np.nan))
    return heights, ~np.isfinite(heights)


def _check_metres(crs) -> None:
    units = (crs.linear_units or "").lower()
    if units not in ("metre", "meter", "m", "metres", "meters"):
        raise ValueError(f"the raster's CRS has linear units '{crs.linear_units}'; metres are required "
                         "(or a geographic CRS, which is reprojected)")


def _reprojected(source, source_crs):
    """The raster on a local transverse Mercator grid, square cells of the source's finer cell size in
    metres (no axis thinned), bilinear: every target node mapped into the source's pixel coordinates
    (:func:`_source_pixels`) and sampled there (:func:`scipy.ndimage.map_coordinates`, order 1); a node
    whose four source cells include NODATA, or outside the source, is NODATA (NaN)."""
    from rasterio.warp import calculate_default_transform  # noqa: PLC0415
    from scipy import ndimage  # noqa: PLC0415

    left, bottom, right, top = source.bounds
    lon, lat = crs_transformer(source_crs.to_wkt(), WGS84_LONLAT).transform(0.5 * (left + right), 0.5 * (bottom + top))
    target = local_transverse_mercator(lon, lat)
    cell_m = _finer_cell_m(source, source_crs, lat)
    transform, width, height = calculate_default_transform(source_crs, target, source.width, source.height,
                                                           *source.bounds, resolution=(cell_m, cell_m))
    check_grid_size(width, height, "the reprojected raster")
    if max(width, height) * cell_m > MAX_EXTENT_M:
        raise ValueError(f"the reprojected raster would be {width} x {height} cells of {cell_m:g} m")
    heights, _ = _band(source)
    source_col, source_row = _source_pixels(transform, width, height, target, source_crs.to_wkt(), ~source.transform)
    out = ndimage.map_coordinates(heights, [source_row - 0.5, source_col - 0.5], order=1, mode="constant",
                                  cval=np.nan, prefilter=False)
    return out, ~np.isfinite(out), transform, target


def _source_pixels(transform, width: int, height: int, target: str, source_crs: str, inverse):
    """The source pixel coordinates (column, row; GDAL's: a pixel's centre at +0.5) of every target cell
    centre: mapped exactly (pyproj) on a lattice of every :data:`LATTICE_STEP`-th node and the last one,
    bilinear in between (the mapping is smooth: within 2e-4 pixel of the exact one over a 1 deg tile of
    1 arc-second cells, docs/geo.md), so PROJ runs on 1/256 of the nodes."""
    lattice_cols = _lattice(width)
    lattice_rows = _lattice(height)
    cols, rows = np.meshgrid(lattice_cols + 0.5, lattice_rows + 0.5)
    x = transform.a * cols + transform.b * rows + transform.c
    y = transform.d * cols + transform.e * rows + transform.f
    sx, sy = crs_transformer(target, source_crs).transform(x, y)
    lattice_col = inverse.a * sx + inverse.b * sy + inverse.c
    lattice_row = inverse.d * sx + inverse.e * sy + inverse.f
    return _between(lattice_col, lattice_cols, lattice_rows, width, height), \
        _between(lattice_row, lattice_cols, lattice_rows, width, height)


def _lattice(n: int) -> np.ndarray:
    return np.unique(np.concatenate([np.arange(0, n, LATTICE_STEP), [n - 1]])).astype(float)


def _between(values: np.ndarray, lattice_cols: np.ndarray, lattice_rows: np.ndarray, width: int, height: int) -> np.ndarray:
    """``values`` on the lattice, bilinear at every node of the (height, width) grid (separable: along
    the columns, then along the rows)."""
    def weights(lattice, n):
        nodes = np.arange(n, dtype=float)
        k = np.clip(np.searchsorted(lattice, nodes, side="right") - 1, 0, max(len(lattice) - 2, 0))
        step = np.diff(lattice)[k] if len(lattice) > 1 else np.ones(n)
        return k, (nodes - lattice[k]) / step

    kc, wc = weights(lattice_cols, width)
    kr, wr = weights(lattice_rows, height)
    along = values[:, kc] * (1.0 - wc) + values[:, np.minimum(kc + 1, len(lattice_cols) - 1)] * wc
    return along[kr] * (1.0 - wr)[:, None] + along[np.minimum(kr + 1, len(lattice_rows) - 1)] * wr[:, None]


def _finer_cell_m(source, source_crs, lat_deg: float) -> float:
    """The source's smaller cell side in metres at the raster's centre (degrees through the WGS 84
    radii; a rotated projected raster: its own cell sides)."""
    a, b, _, d, e, _ = tuple(source.transform)[:6]
    side_x, side_y = float(np.hypot(a, d)), float(np.hypot(b, e))
    if source_crs.is_geographic:
        east_m, north_m = metres_per_degree(lat_deg)
        return min(side_x * east_m, side_y * north_m)
    return min(side_x, side_y)


def _as_dem(path: Path, heights, invalid, transform, grid_crs: str, source_transform, reprojected_from,
            height_unit: str) -> Dem:
    """Rows flipped to run south to north; the lower-left cell centre becomes the ENU origin."""
    nrows, ncols = heights.shape
    dx, dy = abs(transform.a), abs(transform.e)
    mask = np.ascontiguousarray(invalid[::-1])  # north-up: row 0 is the northern edge
    z_m, filled = fill_nodata(heights[::-1], mask)
    origin = (transform.c + 0.5 * dx, transform.f - (nrows - 0.5) * dy)
    geo = GeoReference(grid_crs, (float(origin[0]), float(origin[1])),
                       transform=tuple(float(v) for v in tuple(source_transform)[:6]), source_crs=reprojected_from)
    terrain = GridTerrain(x_m=np.arange(ncols) * dx, y_m=np.arange(nrows) * dy, z_m=np.ascontiguousarray(z_m), geo=geo)
    return Dem(terrain, geo.origin_crs, (dx, dy), filled, str(path), filled_mask=mask if filled else None,
               height_unit=height_unit)
