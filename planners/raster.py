"""Any single-band GDAL raster (GeoTIFF, ...) as a geo-referenced :class:`planners.dem.Dem`, through rasterio.

rasterio and pyproj (the ``geo`` extra) are imported only here, when a raster is read.

* A north-up raster in a projected CRS in metres (UTM, a national grid) is used on its own grid:
  ENU is the CRS shifted to the lower-left cell's centre (the registration of :mod:`planners.dem`:
  nodes at cell centres, where GDAL puts a cell's value).
* A raster in a geographic CRS (degrees: SRTM, Copernicus DEM tiles) or with a rotated transform is
  reprojected onto a local transverse Mercator grid centred on the raster (WGS 84, scale 1;
  :func:`planners.georef.local_transverse_mercator`), at the source's mean cell size in metres,
  square cells: every target node mapped exactly (pyproj) into the source and sampled bilinearly.

NODATA cells are filled as the other readers fill them. The CRS, the source transform and (after a
reprojection) the source CRS are kept in ``terrain.geo``. Reference: rasterio documentation,
"Reprojection" (https://rasterio.readthedocs.io/en/stable/topics/reproject.html) for the target grid.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from planners.dem import MAX_EXTENT_M, Dem, check_grid_size, fill_nodata
from planners.georef import GeoReference, local_transverse_mercator
from planners.terrain import GridTerrain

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
    return _as_dem(path, heights, invalid, transform, grid_crs, source_transform, reprojected_from)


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
    """The raster on a local transverse Mercator grid, square cells of the mean source size.

    Each target node is mapped exactly to the source's pixel coordinates (pyproj, then the inverse
    affine transform) and sampled bilinearly there (:func:`scipy.ndimage.map_coordinates`, order 1);
    a node whose four source cells include NODATA, or outside the source, is NODATA. (GDAL's warper
    approximates the transformation to 1/8 pixel, which shows as a bias of that size.)
    """
    from pyproj import Transformer  # noqa: PLC0415
    from rasterio.warp import calculate_default_transform  # noqa: PLC0415
    from scipy import ndimage  # noqa: PLC0415

    left, bottom, right, top = source.bounds
    to_lonlat = Transformer.from_crs(source_crs.to_wkt(), "EPSG:4326", always_xy=True)
    lon, lat = to_lonlat.transform(0.5 * (left + right), 0.5 * (bottom + top))
    target = local_transverse_mercator(lon, lat)
    default, _, _ = calculate_default_transform(source_crs, target, source.width, source.height, *source.bounds)
    cell_m = 0.5 * (abs(default.a) + abs(default.e))
    transform, width, height = calculate_default_transform(source_crs, target, source.width, source.height,
                                                           *source.bounds, resolution=(cell_m, cell_m))
    check_grid_size(width, height, "the reprojected raster")
    if max(width, height) * cell_m > MAX_EXTENT_M:
        raise ValueError(f"the reprojected raster would be {width} x {height} cells of {cell_m:g} m")
    heights, _ = _band(source)
    cols, rows = np.meshgrid(np.arange(width) + 0.5, np.arange(height) + 0.5)
    x, y = _apply(transform, cols, rows)  # target cell centres in the target CRS
    sx, sy = Transformer.from_crs(target, source_crs.to_wkt(), always_xy=True).transform(x, y)
    source_col, source_row = _apply(~source.transform, sx, sy)
    out = ndimage.map_coordinates(heights, [source_row - 0.5, source_col - 0.5], order=1, mode="constant",
                                  cval=np.nan, prefilter=False)
    return out, ~np.isfinite(out), transform, target


def _apply(affine, u, v):
    """An affine transform applied to arrays (GDAL order: ``x = a u + b v + c``, ``y = d u + e v + f``)."""
    return affine.a * u + affine.b * v + affine.c, affine.d * u + affine.e * v + affine.f


def _as_dem(path: Path, heights, invalid, transform, grid_crs: str, source_transform, reprojected_from) -> Dem:
    """Rows flipped to run south to north; the lower-left cell centre becomes the ENU origin."""
    nrows, ncols = heights.shape
    dx, dy = abs(transform.a), abs(transform.e)
    z_m, filled = fill_nodata(heights[::-1], invalid[::-1])  # north-up: row 0 is the northern edge
    origin = (transform.c + 0.5 * dx, transform.f - (nrows - 0.5) * dy)
    geo = GeoReference(grid_crs, (float(origin[0]), float(origin[1])),
                       transform=tuple(float(v) for v in tuple(source_transform)[:6]), source_crs=reprojected_from)
    terrain = GridTerrain(x_m=np.arange(ncols) * dx, y_m=np.arange(nrows) * dy, z_m=np.ascontiguousarray(z_m), geo=geo)
    return Dem(terrain, geo.origin_crs, (dx, dy), filled, str(path))
