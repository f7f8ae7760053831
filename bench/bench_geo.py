"""Geodesy costs and accuracy: JSBSim's step on a map's own frame, and the reprojection of a raster in degrees.

Run: ``python -m bench.bench_geo [--quick]``. Prints two tables and writes ``bench/results/geo.json``.

1. The JSBSim plant (c172p, 120 Hz) flying 10 km straight on a flat UTM 32N map at 11.8 E, 47 N
   (2.05 deg of grid convergence), once with the map's frame (:class:`planners.geoframe.GridFrame`:
   pyproj at every step) and once with a tangent plane at the map's origin (JSBSim's frame without
   geo-reference): CPU per step, and how far JSBSim's own latitude/longitude is from pyproj's
   conversion of the flown ENU position; and the same plant over dem_front's flat earth (linear,
   no pyproj) with both frames.
2. A raster in degrees (matplotlib's Jacksboro sample as a GeoTIFF: a 120 x 108 crop and the whole
   365 x 403 grid; a 1200 x 1200 3-arc-second tile of smooth synthetic terrain) reprojected onto the
   local transverse Mercator grid three ways on the same grid: this project's reader (its
   reprojection step, band read included: pyproj on a lattice), pyproj at every node (the reference),
   and :func:`rasterio.warp.reproject` (bilinear, ``tolerance=0``, ``XSCALE=YSCALE=1``; and its default
   kernel; the band already read). Wall time (best of 3), the largest node difference from the reference, and how far the
   terrain between the nodes (bilinear over the target grid at 20 000 random points) is from the
   source's own bilinear surface.
3. Where GDAL's warper samples a plane (the source's row index) against where pyproj maps the nodes.
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import tempfile
import time
from pathlib import Path

import numpy as np
import rasterio
from pyproj import Transformer
from rasterio.enums import Resampling
from rasterio.transform import from_origin
from rasterio.warp import calculate_default_transform, reproject
from scipy import ndimage

from aircraft.jsbsim_adapter import GeodeticReference
from aircraft.jsbsim_plant import JSBSimPlant
from aircraft.types import Command, InitialCondition
from planners import raster
from planners.dem import _matplotlib_sample_data
from planners.geoframe import GridFrame
from planners.georef import GeoReference
from planners.terrain import GridTerrain

RESULTS = Path(__file__).resolve().parent / "results" / "geo.json"


def plant_rows(distance_m: float) -> list[dict]:
    side_m = distance_m + 4000.0
    x, y = Transformer.from_crs("EPSG:4326", "EPSG:32632", always_xy=True).transform(11.8, 47.0)
    geo = GeoReference("EPSG:32632", (x - side_m / 2, y - side_m / 2))
    axis = np.linspace(0.0, side_m, 15)
    terrain = GridTerrain(axis, axis, np.full((15, 15), 400.0), geo=geo)
    lon0, lat0 = geo.origin_lonlat()
    frames = {"map frame (pyproj)": GridFrame(geo, terrain.x_bounds_m, terrain.y_bounds_m),
              "tangent plane at the origin": GeodeticReference(lat0, lon0, 0.0)}
    rows = []
    for name, frame in frames.items():
        plant = JSBSimPlant("c172p", terrain, reference=frame)
        state = plant.reset(InitialCondition(np.array([2000.0, 2000.0, 900.0]), math.radians(45.0), 0.0, 50.0), seed=0)
        command, steps, worst_m = Command(0.0, 0.0, 50.0), 0, 0.0
        cpu_s = 0.0
        while math.dist(state.position_m[:2], (2000.0, 2000.0)) < distance_m and plant.termination is None:
            start = time.process_time()
            state = plant.step(command)
            cpu_s += time.process_time() - start
            steps += 1
            if steps % 60 == 0:
                lon, lat = geo.enu_to_lonlat(*state.position_m[:2])
                fdm = plant._fdm  # noqa: SLF001 (JSBSim's own position properties)
                east_m = 111_320.0 * math.cos(math.radians(float(lat)))
                worst_m = max(worst_m, math.hypot((fdm["position/long-gc-deg"] - float(lon)) * east_m,
                                                  (fdm["position/lat-geod-deg"] - float(lat)) * 111_132.0))
        plant.close()
        rows.append({"frame": name, "steps": steps, "cpu_us_per_step": 1e6 * cpu_s / steps, "jsbsim_vs_pyproj_max_m": worst_m})
    return rows


def flat_earth_rows(repeats: int = 1200) -> list[dict]:
    """The c172p over dem_front (a local flat earth: linear, no pyproj) with its map frame and with a tangent
    plane at the origin: ``repeats`` calls of ``advance(command, 6)``, CPU per plant step."""
    from pipeline.config.scenario import load_scenario  # noqa: PLC0415 (the scenario loader only here)

    terrain = load_scenario("dem_front").terrain
    lon0, lat0 = terrain.geo.origin_lonlat()
    frames = {"dem_front: map frame (flat earth)": GridFrame(terrain.geo, terrain.x_bounds_m, terrain.y_bounds_m),
              "dem_front: tangent plane": GeodeticReference(lat0, lon0, 0.0)}
    rows = []
    for name, frame in frames.items():
        plant = JSBSimPlant("c172p", terrain, reference=frame)
        plant.reset(InitialCondition(np.array([1000.0, 1000.0, 1500.0]), math.radians(30.0), 0.0, 50.0), seed=0)
        start = time.process_time()
        for _ in range(repeats):
            plant.advance(Command(0.0, 0.0, 50.0), 6)
        rows.append({"frame": name, "steps": 6 * repeats, "cpu_us_per_step": 1e6 * (time.process_time() - start) / (6 * repeats),
                     "jsbsim_vs_pyproj_max_m": math.nan})
        plant.close()
    return rows


def _write_degrees(path: Path, heights: np.ndarray, west: float, north: float, cell_deg: float) -> Path:
    with rasterio.open(path, "w", driver="GTiff", width=heights.shape[1], height=heights.shape[0], count=1,
                       dtype="float32", crs="EPSG:4326", transform=from_origin(west, north, cell_deg, cell_deg)) as out:
        out.write(heights.astype("float32"), 1)
    return path


def rasters(folder: Path, quick: bool) -> dict[str, Path]:
    with np.load(_matplotlib_sample_data("jacksboro_fault_dem.npz")) as archive:
        elevation = np.asarray(archive["elevation"], dtype=float)
        cell, west, north = float(archive["dx"]), float(archive["xmin"]), float(archive["ymin"])
    out = {"jacksboro crop 120 x 108": _write_degrees(folder / "crop.tif", elevation[100:220, 150:258], west + 150 * cell,
                                                        north - 100 * cell, cell),
           "jacksboro 344 x 403": _write_degrees(folder / "full.tif", elevation, west, north, cell)}
    if not quick:
        i, j = np.mgrid[0:1200, 0:1200] / 1200.0
        smooth = 800.0 + 300.0 * np.sin(7.0 * i) * np.cos(5.0 * j) + 80.0 * np.sin(31.0 * i + 17.0 * j)
        out["synthetic 1 deg tile 1200 x 1200"] = _write_degrees(folder / "tile.tif", smooth, 8.0, 47.0, 1.0 / 1200.0)
    return out


def _best_of(function, repeats: int = 3):
    best, value = math.inf, None
    for _ in range(repeats):
        start = time.perf_counter()
        value = function()
        best = min(best, time.perf_counter() - start)
    return best, value


def reprojection_rows(quick: bool) -> list[dict]:
    rows = []
    with tempfile.TemporaryDirectory() as work:
        for name, path in rasters(Path(work), quick).items():
            with rasterio.open(path) as source:
                heights = source.read(1).astype(float)
                ours_s, (ours, _, transform, target) = _best_of(
                    lambda source=source: raster._reprojected(source, source.crs))  # noqa: SLF001 (the step itself)
                height, width = ours.shape
                cols, rows_ = np.meshgrid(np.arange(width) + 0.5, np.arange(height) + 0.5)

                def exact(cols=cols, rows_=rows_, transform=transform, target=target, source=source, heights=heights):
                    x, y = transform.a * cols + transform.c, transform.e * rows_ + transform.f
                    sx, sy = Transformer.from_crs(target, "EPSG:4326", always_xy=True).transform(x, y)
                    inverse = ~source.transform
                    col, row = inverse.a * sx + inverse.c, inverse.e * sy + inverse.f
                    return ndimage.map_coordinates(heights, [row - 0.5, col - 0.5], order=1, mode="constant", cval=np.nan,
                                                   prefilter=False)

                exact_s, reference = _best_of(exact)
                coarse = _mean_cell_between_nodes(source, heights, target)
                methods = {"this reader (pyproj on a lattice)": (ours_s, ours), "pyproj at every node": (exact_s, reference)}
                for label, options in (("rasterio.warp.reproject, point kernel", {"XSCALE": 1, "YSCALE": 1}),
                                       ("rasterio.warp.reproject, default kernel", {})):
                    def warp(options=options, transform=transform, target=target, source=source, heights=heights,
                             shape=(height, width)):
                        out = np.full(shape, np.nan)
                        reproject(heights, out, src_transform=source.transform, src_crs=source.crs, src_nodata=np.nan,
                                  dst_transform=transform, dst_crs=target, dst_nodata=np.nan,
                                  resampling=Resampling.bilinear, tolerance=0.0, **options)
                        return out
                    warp_s, warped = _best_of(warp)
                    methods[label] = (warp_s, warped)
                rng = np.random.default_rng(0)
                qc, qr = rng.uniform(2, width - 2, 20_000), rng.uniform(2, height - 2, 20_000)
                qx, qy = transform.a * qc + transform.c, transform.e * qr + transform.f
                lon, lat = Transformer.from_crs(target, "EPSG:4326", always_xy=True).transform(qx, qy)
                inverse = ~source.transform
                sc, sr = inverse.a * lon + inverse.c - 0.5, inverse.e * lat + inverse.f - 0.5
                inside = (sc > 0) & (sr > 0) & (sc < source.width - 1) & (sr < source.height - 1)
                truth = ndimage.map_coordinates(heights, [sr, sc], order=1)
                valid = np.isfinite(reference)
                for label, (seconds, grid) in methods.items():
                    both = valid & np.isfinite(grid)
                    between = ndimage.map_coordinates(grid, [qr - 0.5, qc - 0.5], order=1)
                    off = np.abs(between - truth)[inside & np.isfinite(between)]
                    rows.append({"raster": name, "nodes": int(height * width), "method": label, "ms": 1e3 * seconds,
                                 "nodes_vs_exact_max_m": float(np.max(np.abs(grid[both] - reference[both]))),
                                 "between_nodes_max_m": float(off.max()), "between_nodes_rms_m": float(np.sqrt(np.mean(off**2)))})
                rows.append({"raster": name, "nodes": coarse["nodes"], "method": "pyproj at every node, mean cell (before)",
                             "ms": math.nan, "nodes_vs_exact_max_m": math.nan, **coarse["between"]})
    return rows


def _mean_cell_between_nodes(source, heights, target) -> dict:
    """The terrain between the nodes of the grid the reader used before 2026-12-24: square cells of the
    source's mean cell size in metres (thinning the finer axis), every node mapped by pyproj."""
    default, _, _ = calculate_default_transform(source.crs, target, source.width, source.height, *source.bounds)
    cell_m = 0.5 * (abs(default.a) + abs(default.e))
    transform, width, height = calculate_default_transform(source.crs, target, source.width, source.height, *source.bounds,
                                                           resolution=(cell_m, cell_m))
    to_source = Transformer.from_crs(target, "EPSG:4326", always_xy=True)
    inverse = ~source.transform

    def sample(cols, rows):
        lon, lat = to_source.transform(transform.a * cols + transform.c, transform.e * rows + transform.f)
        return inverse.a * lon + inverse.c - 0.5, inverse.e * lat + inverse.f - 0.5

    cols, rows = np.meshgrid(np.arange(width) + 0.5, np.arange(height) + 0.5)
    sc, sr = sample(cols, rows)
    grid = ndimage.map_coordinates(heights, [sr, sc], order=1, mode="constant", cval=np.nan, prefilter=False)
    rng = np.random.default_rng(0)
    qc, qr = rng.uniform(2, width - 2, 20_000), rng.uniform(2, height - 2, 20_000)
    sc, sr = sample(qc, qr)
    inside = (sc > 0) & (sr > 0) & (sc < source.width - 1) & (sr < source.height - 1)
    off = np.abs(ndimage.map_coordinates(grid, [qr - 0.5, qc - 0.5], order=1) - ndimage.map_coordinates(heights, [sr, sc], order=1))
    off = off[inside & np.isfinite(off)]
    return {"nodes": int(width * height),
            "between": {"between_nodes_max_m": float(off.max()), "between_nodes_rms_m": float(np.sqrt(np.mean(off**2)))}}


def gdal_plane_offset() -> dict:
    """Where GDAL's warper samples: a 120 x 100 raster of 3" cells whose value is its row (a plane),
    reprojected with ``tolerance=0`` and the point kernel onto the reader's grid; the value at a node is
    the source row GDAL sampled, against the row pyproj maps the node to (pixels)."""
    rows, cols = 120, 100
    cell = 1.0 / 1200.0
    source = from_origin(-84.4, 36.7, cell, cell)
    row_index = np.mgrid[0:rows, 0:cols][0].astype(float)
    with tempfile.TemporaryDirectory() as work:
        path = Path(work) / "rows.tif"
        with rasterio.open(path, "w", driver="GTiff", width=cols, height=rows, count=1, dtype="float64", crs="EPSG:4326",
                           transform=source) as out:
            out.write(row_index, 1)
        with rasterio.open(path) as opened:
            _, _, transform, target = raster._reprojected(opened, opened.crs)  # noqa: SLF001 (the reader's grid)
            height, width = raster._reprojected(opened, opened.crs)[0].shape  # noqa: SLF001
    warped = np.full((height, width), np.nan)
    reproject(row_index, warped, src_transform=source, src_crs="EPSG:4326", src_nodata=np.nan, dst_transform=transform,
              dst_crs=target, dst_nodata=np.nan, resampling=Resampling.bilinear, tolerance=0.0, XSCALE=1, YSCALE=1)
    c, r = np.meshgrid(np.arange(width) + 0.5, np.arange(height) + 0.5)
    lon, lat = Transformer.from_crs(target, "EPSG:4326", always_xy=True).transform(transform.a * c + transform.c,
                                                                                   transform.e * r + transform.f)
    exact_row = (36.7 - lat) / cell - 0.5
    exact_col = (lon + 84.4) / cell - 0.5
    inside = (exact_row > 1) & (exact_row < rows - 2) & (exact_col > 1) & (exact_col < cols - 2) & np.isfinite(warped)
    off = (warped - exact_row)[inside]
    return {"row_offset_max_px": float(np.max(np.abs(off))), "row_offset_mean_px": float(np.mean(off))}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="a 3 km flight and the two Jacksboro rasters only")
    args = parser.parse_args(argv)
    flight = plant_rows(3000.0 if args.quick else 10_000.0) + flat_earth_rows(300 if args.quick else 1200)
    print(f"{'frame':36} {'steps':>6} {'CPU us/step':>12} {'JSBSim vs pyproj (m)':>21}")
    for row in flight:
        print(f"{row['frame']:36} {row['steps']:6d} {row['cpu_us_per_step']:12.1f} {row['jsbsim_vs_pyproj_max_m']:21.3g}")
    reprojected = reprojection_rows(args.quick)
    print(f"\n{'raster':34} {'method':40} {'ms':>8} {'nodes vs exact (m)':>19} {'between nodes max / rms (m)':>28}")
    for row in reprojected:
        print(f"{row['raster']:34} {row['method']:40} {row['ms']:8.1f} {row['nodes_vs_exact_max_m']:19.2e} "
              f"{row['between_nodes_max_m']:14.3f} / {row['between_nodes_rms_m']:.3f}")
    plane = gdal_plane_offset()
    print(f"\nGDAL's sampled source row on a plane, against pyproj's: max {plane['row_offset_max_px']:.4f} px, "
          f"mean {plane['row_offset_mean_px']:+.4f} px")
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    payload = {"python": platform.python_version(), "machine": platform.machine(), "flight": flight, "reprojection": reprojected,
               "gdal_plane": plane}
    RESULTS.write_text(json.dumps(payload, indent=2) + "\n")  # NaN: what a row does not measure
    print(RESULTS)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
