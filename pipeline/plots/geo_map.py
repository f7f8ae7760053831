"""An exported KML drawn back over the scenario's terrain: the proof that the file lands where it should.

The KML is parsed back (its ``LineString`` and ``Point`` placemarks, longitude, latitude and
altitude), converted to the scenario's ENU frame through the terrain's geo-reference and drawn
over the hillshaded top view of :mod:`pipeline.plots.terrain`, with longitude and latitude on
secondary axes. A line that does not sit on the path it came from would show here.
"""

from __future__ import annotations

import io
import xml.etree.ElementTree as ET
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.ticker import FormatStrFormatter, MaxNLocator

from flightworthy.protocols import Terrain
from pipeline.io import write_bytes_atomic
from pipeline.plots.terrain import draw_top_view, figure_png_bytes

_NS = {"kml": "http://www.opengis.net/kml/2.2"}
_STYLES = {"planned path": ("tab:blue", "-", 3.2), "mission": ("gold", "--", 1.8), "flown track": ("tab:red", "-", 0.9)}


def read_kml(path) -> tuple[list[tuple[str, np.ndarray]], list[tuple[str, np.ndarray]]]:
    """The lines and points of a KML file: ``(name, (n, 3) lon, lat, alt)`` each."""
    root = ET.parse(path).getroot()
    lines, points = [], []
    for placemark in root.iter(f"{{{_NS['kml']}}}Placemark"):
        name = placemark.findtext("kml:name", default="", namespaces=_NS)
        for kind, out in (("LineString", lines), ("Point", points)):
            text = placemark.findtext(f"kml:{kind}/kml:coordinates", default=None, namespaces=_NS)
            if text:
                out.append((name, np.array([[float(v) for v in c.split(",")] for c in text.split()])))
    return lines, points


def kml_map_figure(terrain: Terrain, geo, kml_file, *, title: str = ""):
    lines, points = read_kml(kml_file)
    fig, ax = plt.subplots(figsize=(7.0, 5.6), constrained_layout=True)
    mappable = draw_top_view(ax, terrain, resolution=220, contours=8)
    for name, lla in lines:
        x, y = geo.lonlat_to_enu(lla[:, 0], lla[:, 1])
        colour, style, width = _STYLES.get(name, ("white", "-", 1.0))
        ax.plot(x, y, style, color=colour, linewidth=width, label=f"{name} (KML)")
    for i, (_, lla) in enumerate(points):
        x, y = geo.lonlat_to_enu(lla[:, 0], lla[:, 1])
        ax.plot(x, y, "X", color="crimson", markeredgecolor="black", markersize=8,
                label="violations (KML placemarks)" if i == 0 else None)
    _lon_lat_axes(ax, terrain, geo)
    fig.colorbar(mappable, ax=ax, shrink=0.8, label="terrain height above mean sea level (m)")
    ax.legend(loc="lower left", fontsize=8, framealpha=0.85)
    ax.set_title(title, fontsize=10)
    return fig


def _lon_lat_axes(ax, terrain: Terrain, geo) -> None:
    """Longitude on top and latitude on the right, along the map's middle lines (linear fits: a
    map of tens of km is linear in them to well under a tick's width)."""
    (x0, x1), (y0, y1) = terrain.x_bounds_m, terrain.y_bounds_m
    xs, ys = np.linspace(x0, x1, 50), np.linspace(y0, y1, 50)
    lon, _ = geo.enu_to_lonlat(xs, np.full_like(xs, 0.5 * (y0 + y1)))
    _, lat = geo.enu_to_lonlat(np.full_like(ys, 0.5 * (x0 + x1)), ys)
    (a_lon, b_lon), (a_lat, b_lat) = np.polyfit(xs, lon, 1), np.polyfit(ys, lat, 1)
    top = ax.secondary_xaxis("top", functions=(lambda x: a_lon * x + b_lon, lambda v: (v - b_lon) / a_lon))
    right = ax.secondary_yaxis("right", functions=(lambda y: a_lat * y + b_lat, lambda v: (v - b_lat) / a_lat))
    for axis in (top.xaxis, right.yaxis):
        axis.set_major_locator(MaxNLocator(5))
        axis.set_major_formatter(FormatStrFormatter("%.3f"))
    top.set_xlabel("longitude (deg)")
    right.set_ylabel("latitude (deg)")


def _palette_png(png: bytes, colours: int = 192) -> bytes:
    """The PNG with an adaptive palette: a hillshade compresses badly in true colour (a third of the size)."""
    from PIL import Image  # noqa: PLC0415 (pillow: a dependency of matplotlib)

    out = io.BytesIO()
    Image.open(io.BytesIO(png)).convert("RGB").quantize(colours, method=Image.Quantize.MEDIANCUT).save(out, "PNG", optimize=True)
    return out.getvalue()


def write_kml_map_png(path: str | Path, terrain: Terrain, geo, kml_file, *, title: str = "") -> Path:
    fig = kml_map_figure(terrain, geo, kml_file, title=title)
    try:
        return write_bytes_atomic(path, _palette_png(figure_png_bytes(fig, dpi=100)))
    finally:
        plt.close(fig)
