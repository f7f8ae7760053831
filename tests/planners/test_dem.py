"""DEM loading (planners/dem.py): ESRI ASCII grids, .npz grids and matplotlib's Jacksboro sample, malformed files."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from planners import dem as dem_io
from tests.helpers import DATA_DIR as DATA

# ------------------------------------------------------------------------------------------ .asc


def test_asc_rows_north_to_south_origin_and_nodata_fill():
    dem = dem_io.load_dem(DATA / "nodata.asc")
    t = dem.terrain
    np.testing.assert_array_equal(t.x_m, np.arange(5) * 30.0)
    np.testing.assert_array_equal(t.y_m, np.arange(4) * 30.0)
    # the file's last row is the southern edge, y = 0
    np.testing.assert_array_equal(t.z_m[0, :4], [103, 113, 123, 133])
    np.testing.assert_array_equal(t.z_m[3], [100, 110, 120, t.z_m[3, 3], 140])
    assert dem.nodata_filled == 4
    # xllcorner: the first node is half a cell in from the corner
    assert dem.origin_xy == (500015.0, 4000015.0)
    assert t.height(60.0, 0.0) == 123.0


def test_asc_nodata_takes_a_nearest_valid_value():
    text = (DATA / "nodata.asc").read_text().split("\n")
    rows = [[float(v) for v in line.split()] for line in text[6:] if line.strip()]
    raw = np.array(rows)[::-1]  # south to north
    invalid = raw == -9999
    z = dem_io.load_dem(DATA / "nodata.asc").terrain.z_m
    valid_cells = np.argwhere(~invalid)
    for iy, ix in np.argwhere(invalid):
        distance = np.hypot(valid_cells[:, 0] - iy, valid_cells[:, 1] - ix)
        nearest = valid_cells[np.isclose(distance, distance.min())]
        assert z[iy, ix] in {raw[a, b] for a, b in nearest}
    np.testing.assert_array_equal(z[~invalid], raw[~invalid])


def _write_asc(tmp_path, header: str, rows: str, name="g.asc") -> Path:
    path = tmp_path / name
    path.write_text(header.strip() + "\n" + rows.strip() + "\n")
    return path


HEADER = "ncols 3\nnrows 2\nxllcenter 0\nyllcenter 0\ncellsize 10"


def test_asc_xllcenter_is_the_first_node(tmp_path):
    dem = dem_io.load_dem(_write_asc(tmp_path, HEADER.replace("xllcenter 0", "xllcenter 100"), "1 2 3\n4 5 6"))
    assert dem.origin_xy == (100.0, 0.0)
    np.testing.assert_array_equal(dem.terrain.z_m, [[4, 5, 6], [1, 2, 3]])


@pytest.mark.parametrize(
    ("header", "rows", "message"),
    [
        ("nrows 2\nxllcorner 0\nyllcorner 0\ncellsize 10", "1 2 3\n4 5 6", "missing ncols"),
        ("ncols 3\nnrows 2\nyllcorner 0\ncellsize 10", "1 2 3\n4 5 6", "missing xllcorner or xllcenter"),
        (HEADER, "1 2 3\n4 5", "expected nrows x ncols = 2 x 3 = 6 values, found 5"),
        (HEADER, "1 2 3\n4 x 6", "'x' is not a number"),
        (HEADER.replace("cellsize 10", "cellsize 0.000833"), "1 2 3\n4 5 6", "looks like degrees"),
        (HEADER.replace("cellsize 10", "cellsize -1"), "1 2 3\n4 5 6", "'cellsize' must be a positive"),
        (HEADER.replace("ncols 3", "ncols 2.5"), "1 2 3\n4 5 6", "'ncols' must be a positive integer"),
        (HEADER + "\nNODATA_value -1", "-1 -1 -1\n-1 -1 -1", "every grid value is NODATA"),
        (HEADER + "\nfoo 3", "1 2 3\n4 5 6", "unknown header key 'foo'"),
        (HEADER.replace("cellsize 10", "cellsize"), "1 2 3\n4 5 6", "header key 'cellsize' needs one number"),
        ("ncols 1\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 10", "1\n2", "at least 2 x 2"),
    ],
)
def test_asc_malformed_raises_clear_value_error(tmp_path, header, rows, message):
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace(")", r"\)")):
        dem_io.load_dem(_write_asc(tmp_path, header, rows))


def test_crop_keeps_nodes_inside_and_moves_the_origin():
    full = dem_io.load_dem(DATA / "nodata.asc")
    cropped = dem_io.load_dem(DATA / "nodata.asc", crop_m=[25.0, 25.0, 95.0, 95.0])
    t = cropped.terrain
    np.testing.assert_array_equal(t.x_m, [0.0, 30.0, 60.0])
    np.testing.assert_array_equal(t.y_m, [0.0, 30.0, 60.0])
    np.testing.assert_array_equal(t.z_m, full.terrain.z_m[1:4, 1:4])
    assert cropped.origin_xy == (500045.0, 4000045.0)
    with pytest.raises(ValueError, match="fewer than 2 x 2 nodes"):
        dem_io.load_dem(DATA / "nodata.asc", crop_m=[0.0, 0.0, 5.0, 5.0])


# ------------------------------------------------------------------------------------------ .npz


def test_npz_grid_shifted_to_origin_with_nan_filled(tmp_path):
    x, y = np.array([100.0, 110.0, 120.0]), np.array([-5.0, 5.0])
    z = np.array([[1.0, np.nan, 3.0], [4.0, 5.0, 6.0]])
    np.savez(tmp_path / "g.npz", x_m=x, y_m=y, z_m=z)
    dem = dem_io.load_dem(tmp_path / "g.npz")
    np.testing.assert_array_equal(dem.terrain.x_m, [0.0, 10.0, 20.0])
    np.testing.assert_array_equal(dem.terrain.y_m, [0.0, 10.0])
    assert dem.terrain.z_m[0, 1] in (1.0, 3.0, 5.0) and dem.nodata_filled == 1
    assert dem.origin_xy == (100.0, -5.0)


@pytest.mark.parametrize(
    ("arrays", "message"),
    [
        ({"x_m": np.arange(3.0), "y_m": np.arange(2.0)}, "missing array"),
        ({"x_m": np.arange(3.0), "y_m": np.arange(2.0), "z_m": np.zeros((3, 2))}, "z_m has shape"),
        ({"x_m": np.array([0.0, 2.0, 1.0]), "y_m": np.arange(2.0), "z_m": np.zeros((2, 3))}, "strictly increasing"),
    ],
)
def test_npz_malformed_raises(tmp_path, arrays, message):
    np.savez(tmp_path / "g.npz", **arrays)
    with pytest.raises(ValueError, match=message):
        dem_io.load_dem(tmp_path / "g.npz")


def test_npz_not_an_archive(tmp_path):
    (tmp_path / "g.npz").write_text("not a zip")
    with pytest.raises(ValueError, match="npz"):
        dem_io.load_dem(tmp_path / "g.npz")


# ------------------------------------------------------------------------------------- jacksboro


def test_jacksboro_units_orientation_and_scale():
    from matplotlib import cbook

    raw = np.load(cbook.get_sample_data("jacksboro_fault_dem.npz", asfileobj=False))
    dem = dem_io.load_package_dem("jacksboro")
    t = dem.terrain
    assert t.z_m.shape == raw["elevation"].shape == (344, 403)
    # first file row is the north edge (its "ymin" key holds the larger latitude): it becomes the last row
    assert float(raw["ymin"]) > float(raw["ymax"])
    np.testing.assert_array_equal(t.z_m[-1], raw["elevation"][0])
    np.testing.assert_array_equal(t.z_m[0], raw["elevation"][-1])
    # metres: 3 arc-seconds is ~92.6 m north and ~92.6 cos(36.6 deg) = ~74.4 m east (sphere, 1 % tolerance)
    lat = math.radians(36.59)
    assert t.x_m[1] == pytest.approx(math.radians(float(raw["dx"])) * 6371000.0 * math.cos(lat), rel=0.01)
    assert t.y_m[1] == pytest.approx(math.radians(float(raw["dy"])) * 6371000.0, rel=0.01)
    assert t.x_bounds_m[0] == 0.0 and t.y_bounds_m[0] == 0.0
    assert 25_000 < t.x_bounds_m[1] < 35_000 and 25_000 < t.y_bounds_m[1] < 35_000
    # heights are metres above sea level, kept unshifted: the Tennessee valley to the Cumberland Mountains
    assert t.z_m.min() == 236.0 and t.max_height_m == 1076.0
    assert dem.origin_xy[0] == pytest.approx(float(raw["xmin"]) + 0.5 * float(raw["dx"]))
    with pytest.raises(ValueError, match="unknown package DEM"):
        dem_io.load_package_dem("atlantis")


# ------------------------------------------------------------------------------------------ geo and streaming


def _asc(tmp_path, name: str, header: str, rows: str) -> Path:
    return _write_asc(tmp_path, header, rows, name=name)


def test_corner_and_centre_registration_are_the_same_grid(tmp_path):
    # GDAL places a cell's value at its centre: xllcorner X and xllcenter X + cellsize / 2 describe one grid,
    # and a position given in the file's coordinates samples the cell the file says it is in
    rows = "1 2 3\n4 5 6\n7 8 9"
    corner = dem_io.load_dem(_asc(tmp_path, "corner.asc", "ncols 3\nnrows 3\nxllcorner 1000\nyllcorner 2000\ncellsize 10", rows), crs="EPSG:32616")
    centre = dem_io.load_dem(_asc(tmp_path, "centre.asc", "ncols 3\nnrows 3\nxllcenter 1005\nyllcenter 2005\ncellsize 10", rows), crs="EPSG:32616")
    assert corner.origin_xy == centre.origin_xy == (1005.0, 2005.0)
    np.testing.assert_array_equal(corner.terrain.z_m, centre.terrain.z_m)
    for dem in (corner, centre):
        geo = dem.terrain.geo
        # the centre of the north-east cell (file row 0, column 2) is at (1025, 2025) in the CRS
        x, y = geo.crs_to_enu(1025.0, 2025.0)
        assert float(dem.terrain.height(x, y)) == 3.0
        # the south-west cell's centre (value 7) is the ENU origin
        assert float(dem.terrain.height(*geo.crs_to_enu(1005.0, 2005.0))) == 7.0
        assert geo.transform == (10.0, 0.0, 1000.0, 0.0, -10.0, 2030.0)


def test_asc_dx_dy_header_form(tmp_path):
    dem = dem_io.load_dem(_asc(tmp_path, "g.asc", "ncols 3\nnrows 2\nxllcorner 0\nyllcorner 0\ndx 10\ndy 20", "1 2 3\n4 5 6"))
    np.testing.assert_array_equal(dem.terrain.x_m, [0.0, 10.0, 20.0])
    np.testing.assert_array_equal(dem.terrain.y_m, [0.0, 20.0])
    assert dem.cell_size_m == (10.0, 20.0)
    assert dem.origin_xy == (5.0, 10.0)


@pytest.mark.parametrize(
    "header, message",
    [
        ("ncols inf\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 10", "header key 'ncols' must be a positive integer"),
        ("ncols 3\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1e308", "header key 'cellsize' 1e+308 m makes the grid"),
        ("ncols 3\nnrows 2\nxllcorner inf\nyllcorner 0\ncellsize 10", "header key 'xllcorner' must be a finite number"),
        ("ncols 3\nnrows 2\nxllcorner 0\nyllcenter nan\ncellsize 10", "header key 'yllcenter' must be a finite number"),
        ("ncols 3\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 10\ndx 10\ndy 10", "both cellsize and dx/dy"),
        ("ncols 3\nnrows 2\nxllcorner 0\nyllcorner 0\ndx 10", "missing cellsize (or dx and dy)"),
        ("ncols 100000\nnrows 100000\nxllcorner 0\nyllcorner 0\ncellsize 10", "nodes is more than"),
        ("ncols 3\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 10\nNODATA_value inf", "'nodata_value' must be a finite"),
    ],
)
def test_asc_header_values_are_validated(tmp_path, header, message):
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace(")", r"\)").replace("+", r"\+")):
        dem_io.load_dem(_asc(tmp_path, "bad.asc", header, "1 2 3\n4 5 6"))


def test_asc_in_degrees_is_refused_by_the_builtin_reader(tmp_path):
    with pytest.raises(dem_io.DegreesGridError, match="looks like degrees"):
        dem_io.load_dem(_asc(tmp_path, "deg.asc", "ncols 3\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 0.000833", "1 2 3\n4 5 6"))


def test_asc_streams_values_across_chunk_boundaries(tmp_path, monkeypatch):
    # 7-byte chunks cut numbers in half: every value must still arrive whole, and in order
    monkeypatch.setattr(dem_io, "_CHUNK_BYTES", 7)
    values = np.arange(40, dtype=float).reshape(5, 8) * 1.25 + 100.0
    rows = "\n".join("  ".join(f"{v:.2f}" for v in row) for row in values)
    dem = dem_io.load_dem(_asc(tmp_path, "s.asc", "ncols 8\nnrows 5\nxllcorner 0\nyllcorner 0\ncellsize 10", rows))
    np.testing.assert_allclose(dem.terrain.z_m, values[::-1])


def test_asc_prj_sidecar_geo_references_the_grid(tmp_path):
    path = _asc(tmp_path, "p.asc", "ncols 3\nnrows 2\nxllcorner 500000\nyllcorner 4000000\ncellsize 30", "1 2 3\n4 5 6")
    assert dem_io.load_dem(path).terrain.geo is None
    path.with_suffix(".prj").write_text("EPSG:32616", encoding="ascii")
    geo = dem_io.load_dem(path).terrain.geo
    assert geo.crs == "EPSG:32616" and geo.origin_crs == (500015.0, 4000015.0)


def test_jacksboro_is_geo_referenced_where_its_file_says():
    dem = dem_io.load_package_dem("jacksboro")
    geo = dem.terrain.geo
    # the file's extent: longitude -84.41375 .. -84.07792, latitude 36.44625 .. 36.73292 (3 arc-second cells)
    lon, lat = geo.origin_lonlat()
    assert lon == pytest.approx(-84.41375 + 0.5 / 1200, abs=1e-9)
    assert lat == pytest.approx(36.44625 + 0.5 / 1200, abs=1e-9)
    east_lon, north_lat = geo.enu_to_lonlat(dem.terrain.x_m[-1], dem.terrain.y_m[-1])
    assert float(east_lon) == pytest.approx(-84.07791667 - 0.5 / 1200, abs=1e-7)
    assert float(north_lat) == pytest.approx(36.73291667 - 0.5 / 1200, abs=1e-7)
    cropped = dem_io.crop_dem(dem, [8000.0, 4000.0, 24000.0, 20000.0]).terrain
    # a crop moves the origin, not the ground: one place, one height, in both frames
    x_full, y_full = geo.lonlat_to_enu(*cropped.geo.enu_to_lonlat(1234.0, 5678.0))
    assert float(dem.terrain.height(x_full, y_full)) == pytest.approx(float(cropped.height(1234.0, 5678.0)), abs=1e-6)


def test_npz_with_dx_dy_spacing(tmp_path):
    z = np.arange(6.0).reshape(2, 3)
    np.savez(tmp_path / "s.npz", z_m=z, dx_m=10.0, dy_m=20.0, x0_m=500.0, y0_m=700.0)
    dem = dem_io.load_dem(tmp_path / "s.npz")
    np.testing.assert_array_equal(dem.terrain.x_m, [0.0, 10.0, 20.0])
    np.testing.assert_array_equal(dem.terrain.y_m, [0.0, 20.0])
    assert dem.origin_xy == (500.0, 700.0) and dem.cell_size_m == (10.0, 20.0)
    np.savez(tmp_path / "bad.npz", z_m=z, dx_m=-1.0, dy_m=20.0)
    with pytest.raises(ValueError, match="dx_m must be one finite number > 0"):
        dem_io.load_dem(tmp_path / "bad.npz")


def _npz_with_header(path, shape, dtype="<f8", data: bytes = b""):
    """An .npz whose z_m.npy has the header of ``shape`` and ``dtype`` and only ``data`` after it (what a zip
    bomb looks like before it is decompressed), beside plain axes."""
    import io
    import zipfile

    def npy(array) -> bytes:
        buffer = io.BytesIO()
        np.save(buffer, array)
        return buffer.getvalue()

    header = io.BytesIO()
    np.lib.format.write_array_header_1_0(header, {"descr": dtype, "fortran_order": False, "shape": shape})
    with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_DEFLATED) as archive:
        archive.writestr("x_m.npy", npy(np.arange(shape[-1], dtype=float)))
        archive.writestr("y_m.npy", npy(np.arange(shape[0], dtype=float)))
        archive.writestr("z_m.npy", header.getvalue() + data)
    return path


def test_npz_zip_bomb_is_refused_from_its_header(tmp_path):
    """20000 x 20000 float64 heights (3.2 GB once decompressed; a zip bomb reached 6.6 GB before failing):
    refused from the array's header, before decompression."""
    path = _npz_with_header(tmp_path / "bomb.npz", (20000, 20000), data=b"\0" * (1 << 20))
    with pytest.raises(ValueError, match=r"array z_m = 20000 x 20000 = 400000000 nodes is more than \d+: .* GiB"):
        dem_io.load_dem(path)


@pytest.mark.parametrize(("z", "fragment"), [
    (np.zeros((4, 4), dtype=[("a", float), ("b", float)]), "dtype [('a', '<f8'), ('b', '<f8')]"),
    (np.zeros((4, 4), dtype=complex), "dtype complex128"),
    (np.full((4, 4), "ab"), "dtype <U2"),
    (np.zeros((4, 4), dtype=bool), "dtype bool"),
    (np.zeros((4, 4, 2)), "at most 2 dimensions"),
])
def test_npz_arrays_must_be_plain_real_numbers(tmp_path, z, fragment):
    path = tmp_path / "grid.npz"
    np.savez(path, x_m=np.arange(4.0) * 10, y_m=np.arange(4.0) * 10, z_m=z)
    with pytest.raises(ValueError) as caught:
        dem_io.load_dem(path)
    assert fragment in str(caught.value)


def test_npz_object_array_is_refused_without_unpickling(tmp_path):
    path = tmp_path / "grid.npz"
    np.savez(path, x_m=np.arange(4.0), y_m=np.arange(4.0), z_m=np.array([1, "a", None], dtype=object))
    with pytest.raises(ValueError, match="dtype object"):
        dem_io.load_dem(path)


def test_npz_axes_that_disagree_with_the_grid_are_refused(tmp_path):
    path = tmp_path / "g.npz"
    np.savez(path, x_m=np.arange(5.0), y_m=np.arange(3.0), z_m=np.zeros((3, 4)))
    with pytest.raises(ValueError, match=r"z_m has shape \(3, 4\), expected \(len\(y_m\), len\(x_m\)\) = \(3, 5\)"):
        dem_io.load_dem(path)
