"""GDAL rasters through rasterio (planners/raster.py): GeoTIFFs written here, in a UTM CRS and in degrees."""

from __future__ import annotations

import numpy as np
import pytest

rasterio = pytest.importorskip("rasterio")
pytest.importorskip("pyproj")

from rasterio.transform import from_origin  # noqa: E402

from planners.georef import metres_per_degree  # noqa: E402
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
    east_m, _ = metres_per_degree(36.65)
    assert dem.cell_size_m[0] == dem.cell_size_m[1] == pytest.approx(cell * east_m)  # the finer side (longitude) in metres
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


def _heights_of(path, unit=None):
    if unit is not None:
        with rasterio.open(path, "r+") as raster:
            raster.set_band_unit(1, unit)
    return load_raster(path).terrain.z_m


@pytest.mark.parametrize("unit, metres", [("ft", 0.3048), ("foot", 0.3048), ("US survey foot", 1200.0 / 3937.0),
                                          ("m", 1.0), ("metre", 1.0)])
def test_band_heights_in_feet_are_converted_to_metres(tmp_path, unit, metres):
    heights = np.full((3, 4), 1000.0, dtype="float32")
    path = _write(tmp_path / "ft.tif", heights, "EPSG:32616", from_origin(500_000.0, 4_000_000.0, 30.0, 30.0))
    np.testing.assert_allclose(_heights_of(path, unit), 1000.0 * metres)
    assert load_raster(path).height_unit == ("metre" if metres == 1.0 else ("foot" if metres == 0.3048 else "US survey foot"))


def test_a_vertical_crs_in_us_survey_feet_is_converted_and_a_contrary_band_unit_refused(tmp_path):
    from rasterio.crs import CRS

    heights = np.full((3, 4), 1000.0, dtype="float32")
    path = _write(tmp_path / "navd88ft.tif", heights, CRS.from_user_input("EPSG:32616+6360"),
                  from_origin(500_000.0, 4_000_000.0, 30.0, 30.0))
    np.testing.assert_allclose(load_raster(path).terrain.z_m, 1000.0 * 1200.0 / 3937.0)  # NAVD88 height (ftUS)
    with pytest.raises(ValueError, match=r"band 1's unit 'm' and the vertical CRS's unit 'US survey foot' disagree"):
        _heights_of(path, "m")


def test_a_height_unit_that_is_not_a_length_this_reader_knows_is_refused(tmp_path):
    path = _write(tmp_path / "odd.tif", np.ones((3, 4), dtype="float32"), "EPSG:32616", from_origin(500_000.0, 4_000_000.0, 30.0, 30.0))
    with pytest.raises(ValueError, match=r"band 1's unit is 'furlong': heights must be in metres or feet"):
        _heights_of(path, "furlong")


def test_filled_nodata_is_kept_with_where_it_is(tmp_path):
    heights = np.full((10, 12), 250.0, dtype="float32")
    heights[1:3, 8:11] = -9999.0  # file rows 1-2 (from the north), columns 8-10
    path = _write(tmp_path / "holes.tif", heights, "EPSG:32616", from_origin(500_000.0, 4_000_000.0, 30.0, 30.0), nodata=-9999.0)
    summary = load_raster(path).filled_summary()
    assert summary["count"] == 6 and summary["fraction"] == pytest.approx(6 / 120)
    assert summary["box_m"] == [240.0, 210.0, 300.0, 240.0]  # columns 8-10, terrain rows 7-8 (south to north)


def test_the_lattice_mapping_is_the_exact_one_within_a_thousandth_of_a_pixel():
    from pyproj import Transformer
    from rasterio.transform import Affine

    from planners import raster
    from planners.georef import local_transverse_mercator

    target = local_transverse_mercator(8.5, 46.5)
    transform = Affine(30.0, 0.0, -40_000.0, 0.0, -30.0, 55_000.0)  # a 1 deg tile of 30 m cells
    source = from_origin(8.0, 47.0, 1.0 / 3600.0, 1.0 / 3600.0)
    width, height = 2500, 3700
    col, row = raster._source_pixels(transform, width, height, target, "EPSG:4326", ~source)
    cols, rows = np.meshgrid(np.arange(width)[::37] + 0.5, np.arange(height)[::41] + 0.5)
    lon, lat = Transformer.from_crs(target, "EPSG:4326", always_xy=True).transform(
        transform.a * cols + transform.c, transform.e * rows + transform.f)
    exact_col, exact_row = (~source).a * lon + (~source).c, (~source).e * lat + (~source).f
    assert np.max(np.abs(col[::41, ::37] - exact_col)) < 1e-3 and np.max(np.abs(row[::41, ::37] - exact_row)) < 1e-3
