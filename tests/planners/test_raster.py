"""GDAL rasters through rasterio (planners/raster.py): GeoTIFFs written here, in a UTM CRS and in degrees."""

from __future__ import annotations

import numpy as np
import pytest

rasterio = pytest.importorskip("rasterio")
pytest.importorskip("pyproj")

from rasterio.transform import from_origin  # noqa: E402

from planners.raster import load_raster  # noqa: E402


def _write(path, heights, crs, transform, nodata=None):
    with rasterio.open(path, "w", driver="GTiff", width=heights.shape[1], height=heights.shape[0], count=1,
                       dtype=heights.dtype, crs=crs, transform=transform, nodata=nodata) as out:
        out.write(heights, 1)
    return path


def test_utm_geotiff_keeps_its_grid_crs_transform_and_fills_nodata(tmp_path):
    heights = np.arange(12.0).reshape(3, 4) + 100.0  # row 0 is the northern edge
    heights[0, 0] = -9999.0
    path = _write(tmp_path / "utm.tif", heights, "EPSG:32616", from_origin(500_000.0, 4_000_000.0, 30.0, 30.0), nodata=-9999.0)
    dem = load_raster(path)
    t = dem.terrain
    np.testing.assert_array_equal(t.x_m, [0.0, 30.0, 60.0, 90.0])
    np.testing.assert_array_equal(t.y_m, [0.0, 30.0, 60.0])
    np.testing.assert_array_equal(t.z_m[0], [108.0, 109.0, 110.0, 111.0])  # the southern row first
    assert dem.nodata_filled == 1 and t.z_m[2, 0] in (101.0, 104.0)
    assert t.geo.origin_crs == (500_015.0, 3_999_925.0)  # the south-west cell's centre
    assert t.geo.transform == (30.0, 0.0, 500_000.0, 0.0, -30.0, 4_000_000.0)
    assert "UTM zone 16N" in t.geo.crs and t.geo.source_crs is None
    # a position in the file's CRS lands on its cell: the centre of file row 1, column 2
    x, y = t.geo.crs_to_enu(500_075.0, 3_999_955.0)
    assert float(t.height(x, y)) == 106.0


def test_geographic_geotiff_is_reprojected_bilinearly_onto_a_local_grid(tmp_path):
    rows, cols = 120, 100
    i, j = np.mgrid[0:rows, 0:cols]
    heights = (300.0 + 2.0 * i + 3.0 * j).astype("float32")  # a plane in cell indices
    cell = 1.0 / 1200.0  # 3 arc-seconds
    path = _write(tmp_path / "deg.tif", heights, "EPSG:4326", from_origin(-84.4, 36.7, cell, cell))
    dem = load_raster(path)
    geo = dem.terrain.geo
    assert geo.source_crs == "EPSG:4326" and "+proj=tmerc" in geo.crs
    assert dem.cell_size_m[0] == dem.cell_size_m[1] and 80.0 < dem.cell_size_m[0] < 90.0
    # inside the footprint, bilinear resampling of a plane gives the plane at every place (no 1/8-pixel bias)
    for lon, lat in [(-84.37, 36.66), (-84.34, 36.63), (-84.32, 36.68)]:
        x, y = geo.lonlat_to_enu(lon, lat)
        col, row = (lon + 84.4) / cell - 0.5, (36.7 - lat) / cell - 0.5
        assert float(dem.terrain.height(x, y)) == pytest.approx(300.0 + 2.0 * row + 3.0 * col, abs=1e-3)


def test_raster_without_crs_is_refused_unless_given(tmp_path):
    heights = np.ones((3, 3), dtype="float32")
    path = _write(tmp_path / "none.tif", heights, None, from_origin(0.0, 90.0, 30.0, 30.0))
    with pytest.raises(ValueError, match="no CRS"):
        load_raster(path)
    assert load_raster(path, crs="EPSG:32616").terrain.geo.origin_crs == (15.0, 15.0)


def test_unreadable_raster_is_a_value_error(tmp_path):
    path = tmp_path / "junk.tif"
    path.write_bytes(b"not a tiff")
    with pytest.raises(ValueError, match="not a readable raster"):
        load_raster(path)


def test_sparse_raster_is_refused_by_what_it_decodes_to(tmp_path):
    """A 14000 x 14000 float32 GeoTIFF with no tile written is 24 kB on disk; read, it took 5 GB. Refused
    from its size in cells before a byte is read."""
    path = tmp_path / "sparse.tif"
    with rasterio.open(path, "w", driver="GTiff", width=14000, height=14000, count=1, dtype="float32", crs="EPSG:32617",
                       transform=from_origin(500000, 4000000, 10, 10), nodata=-9999, tiled=True, sparse_ok=True, compress="deflate"):
        pass  # no tile written
    assert path.stat().st_size < 100_000
    with pytest.raises(ValueError, match=r"14000 x 14000 = 196000000 nodes is more than .* GiB"):
        load_raster(path)
