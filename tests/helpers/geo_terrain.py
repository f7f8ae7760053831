"""Flat geo-referenced maps on projected grids far from their central meridian, for the geodesy tests.

UTM zone 32N at 11.8 E, 47.0 N is 2.8 deg east of the zone's central meridian (9 E): grid convergence
2.05 deg, scale 1.00016. The Swiss grid (EPSG:2056, oblique Mercator about Bern) at 10.2 E, 46.6 N,
in the Engadin: convergence 2.02 deg.
"""

from __future__ import annotations

import numpy as np

from planners.georef import GeoReference
from planners.terrain import GridTerrain

FAR_GRIDS = {"utm32n": ("EPSG:32632", 11.8, 47.0), "ch1903plus": ("EPSG:2056", 10.2, 46.6)}


def flat_map(name: str, *, side_m: float = 14_000.0, height_m: float = 400.0) -> GridTerrain:
    """A flat ``side_m`` square map of :data:`FAR_GRIDS` ``name``, centred on its point (needs pyproj)."""
    from pyproj import Transformer

    crs, lon, lat = FAR_GRIDS[name]
    x, y = Transformer.from_crs("EPSG:4326", crs, always_xy=True).transform(lon, lat)
    geo = GeoReference(crs, (x - 0.5 * side_m, y - 0.5 * side_m))
    axis = np.linspace(0.0, side_m, 15)
    return GridTerrain(axis, axis, np.full((15, 15), height_m), geo=geo)


def write_far_scenario(folder, name: str = "utm32n", *, side_m: float = 14_000.0, cell_m: float = 500.0):
    """A scenario file over a flat ESRI grid (with its ``.prj``) of :data:`FAR_GRIDS` ``name`` in ``folder``."""
    terrain = flat_map(name, side_m=side_m)
    crs = FAR_GRIDS[name][0]
    n = int(round(side_m / cell_m)) + 1
    x0, y0 = terrain.geo.origin_crs
    rows = "\n".join(" ".join(["400"] * n) for _ in range(n))
    (folder / "far.asc").write_text(f"ncols {n}\nnrows {n}\nxllcenter {x0}\nyllcenter {y0}\ncellsize {cell_m}\n{rows}\n",
                                    encoding="ascii")
    (folder / "far.prj").write_text(crs, encoding="ascii")
    path = folder / "far.toml"
    path.write_text(f'name = "far_{name}"\n[terrain]\nkind = "dem"\nfile = "far.asc"\nceiling_m = 3000.0\n'
                    f"[start]\nposition_m = [2000.0, 2000.0, 900.0]\n[goal]\nposition_m = [11000.0, 11000.0, 900.0]\n",
                    encoding="utf-8")
    return path
