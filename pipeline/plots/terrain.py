"""Terrain figures: a hillshaded top view with contours and a 3-D surface, start and goal marked.

The ``draw_*`` functions draw onto axes the caller owns, so other figures (planned paths, flown
trajectories) reuse them and overlay their own lines in the same ENU metres. ``write_terrain_png``
makes the stand-alone figure of ``flightworthy terrain``.
"""

from __future__ import annotations

import io
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.cm
import matplotlib.colors
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.colors import LightSource

from flightworthy.protocols import Terrain
from pipeline.io import write_bytes_atomic

TERRAIN_CMAP = "terrain"
START_STYLE = {"marker": "o", "color": "tab:green", "markeredgecolor": "black", "markersize": 9, "label": "start"}
GOAL_STYLE = {"marker": "*", "color": "tab:red", "markeredgecolor": "black", "markersize": 14, "label": "goal"}


@dataclass(frozen=True)
class TerrainGrid:
    """Terrain heights sampled on a regular grid for drawing: ``z_m`` is (len(y_m), len(x_m))."""

    x_m: np.ndarray
    y_m: np.ndarray
    z_m: np.ndarray


def sample_grid(terrain: Terrain, resolution: int = 200) -> TerrainGrid:
    """Heights on a ``resolution``-node grid along the longer side (about square cells)."""
    (x0, x1), (y0, y1) = terrain.x_bounds_m, terrain.y_bounds_m
    longer = max(x1 - x0, y1 - y0)
    nx = max(2, int(round(resolution * (x1 - x0) / longer)))
    ny = max(2, int(round(resolution * (y1 - y0) / longer)))
    x, y = np.linspace(x0, x1, nx), np.linspace(y0, y1, ny)
    z = terrain.height(*np.meshgrid(x, y))
    return TerrainGrid(x, y, z)


def draw_top_view(ax, terrain: Terrain, *, start_m=None, goal_m=None, resolution: int = 300, contours: int = 12,
                  contour_labels: bool = True):
    """Hillshade + colour by height + contour lines on 2-D axes; returns the mappable for a colorbar.

    ``resolution`` is the number of grid nodes along the longer side: about the pixels the axes
    get on the page is enough (more costs drawing time and PNG bytes and shows nothing more).
    """
    grid = sample_grid(terrain, resolution)
    extent = (grid.x_m[0], grid.x_m[-1], grid.y_m[0], grid.y_m[-1])
    z_range = float(np.ptp(grid.z_m))
    cmap = _land_cmap()
    vmin, vmax = _colour_limits(grid.z_m)
    if z_range > 0:
        dx = (grid.x_m[-1] - grid.x_m[0]) / (len(grid.x_m) - 1)
        dy = (grid.y_m[-1] - grid.y_m[0]) / (len(grid.y_m) - 1)
        shade = LightSource(azdeg=315, altdeg=45)
        rgb = shade.shade(grid.z_m, cmap=cmap, blend_mode="soft", vert_exag=1.0, dx=dx, dy=dy, vmin=vmin, vmax=vmax)
        ax.imshow(rgb, origin="lower", extent=extent, interpolation="bilinear")
    else:
        ax.imshow(grid.z_m, origin="lower", extent=extent, cmap=cmap, vmin=vmin, vmax=vmax)
    # A separate mappable, so a colorbar shows the colour scale, not the (transparent) shaded image.
    mappable = matplotlib.cm.ScalarMappable(norm=matplotlib.colors.Normalize(vmin, vmax), cmap=cmap)
    if z_range > 0 and contours:
        lines = ax.contour(grid.x_m, grid.y_m, grid.z_m, levels=contours, colors="black", linewidths=0.4, alpha=0.6)
        if contour_labels:
            ax.clabel(lines, fontsize=6, fmt="%.0f")
    mark_endpoints(ax, start_m, goal_m)
    ax.set_xlim(extent[0], extent[1])
    ax.set_ylim(extent[2], extent[3])
    ax.set_aspect("equal")
    ax.set_xlabel("x east (m)")
    ax.set_ylabel("y north (m)")
    return mappable


def draw_surface(ax3d, terrain: Terrain, *, start_m=None, goal_m=None, ceiling_m=None, resolution: int = 60):
    """Shaded 3-D surface on 3-D axes (``projection="3d"``); returns the surface."""
    grid = sample_grid(terrain, resolution)
    xx, yy = np.meshgrid(grid.x_m, grid.y_m)
    vmin, vmax = _colour_limits(grid.z_m)
    # Draw in call order (surface first), so markers and later overlays are not hidden by the surface.
    ax3d.computed_zorder = False
    surface = ax3d.plot_surface(
        xx, yy, grid.z_m, cmap=_land_cmap(), vmin=vmin, vmax=vmax, rstride=1, cstride=1, linewidth=0, antialiased=True, alpha=0.9
    )
    mark_endpoints(ax3d, start_m, goal_m, three_d=True, terrain=terrain)
    label_3d_axes(ax3d)
    top = ceiling_m if ceiling_m is not None else float(grid.z_m.max())
    ax3d.set_zlim(min(0.0, float(grid.z_m.min())), max(top, float(grid.z_m.max())))
    _equal_xy_box(ax3d, grid)
    return surface


# the constrained layout's rectangle for a figure whose right panel is a 3-D view: the layout does
# not see mplot3d's z label, which needs the last 3.5 % of the width
Z_LABEL_ROOM = (0.0, 0.0, 0.965, 1.0)


def label_3d_axes(ax3d) -> None:
    """Axis labels of a 3-D view; the z label reads bottom to top (mplot3d turns it upside down at
    some view angles) and sits close enough to the ticks to stay inside the figure."""
    ax3d.set_xlabel("x east (m)", labelpad=2)
    ax3d.set_ylabel("y north (m)", labelpad=2)
    ax3d.zaxis.set_rotate_label(False)
    ax3d.set_zlabel("z up (m)", rotation=90, labelpad=4)
    ax3d.tick_params(labelsize=7, pad=0)


def draw_wind_arrow(ax, speed_mps: float, from_rad: float, turbulence: str | None = None) -> None:
    """An arrow in the top view's upper right corner pointing where the wind blows, labelled with
    its speed and meteorological direction (where it blows from, clockwise from north); nothing in calm air."""
    if not speed_mps or speed_mps <= 0.0:
        return
    to_east, to_north = -np.sin(from_rad), -np.cos(from_rad)  # blows towards the opposite of "from"
    x_c, y_c, half = 0.88, 0.86, 0.07  # axes fraction
    ax.annotate("", xy=(x_c + half * to_east, y_c + half * to_north), xytext=(x_c - half * to_east, y_c - half * to_north),
                xycoords="axes fraction", arrowprops={"arrowstyle": "-|>", "color": "navy", "lw": 2.2})
    text = f"wind {speed_mps:g} m/s\nfrom {np.degrees(from_rad) % 360:.0f} deg"
    if turbulence and turbulence != "none":
        text += f"\n{turbulence} turbulence"
    ax.text(x_c, y_c - 0.11, text, transform=ax.transAxes, ha="center", va="top", fontsize=7, color="navy",
            bbox={"boxstyle": "round,pad=0.2", "fc": "white", "ec": "none", "alpha": 0.75})


def mark_endpoints(ax, start_m=None, goal_m=None, *, three_d: bool = False, terrain: Terrain | None = None) -> None:
    """Mark start and goal (3-D points; only x, y are used on 2-D axes).

    On 3-D axes with ``terrain`` given, a dashed stem drops from each point to the ground.
    """
    for point, style in ((start_m, START_STYLE), (goal_m, GOAL_STYLE)):
        if point is None:
            continue
        x, y, z = (float(v) for v in point)
        if three_d:
            if terrain is not None:
                ground = float(terrain.height(x, y))
                ax.plot([x, x], [y, y], [ground, z], color=style["color"], linestyle="--", linewidth=1.2)
            ax.plot([x], [y], [z], linestyle="none", **style)
        else:
            ax.plot([x], [y], linestyle="none", **style)


def terrain_figure(terrain: Terrain, *, start_m=None, goal_m=None, ceiling_m=None, title: str = ""):
    """Figure with the top view (left, with colorbar) and the 3-D surface (right)."""
    fig = plt.figure(figsize=(13, 5.8), layout="constrained")
    fig.get_layout_engine().set(rect=Z_LABEL_ROOM)
    ax_top = fig.add_subplot(1, 2, 1)
    ax_3d = fig.add_subplot(1, 2, 2, projection="3d")
    mappable = draw_top_view(ax_top, terrain, start_m=start_m, goal_m=goal_m)
    fig.colorbar(mappable, ax=ax_top, label="terrain height (m)", shrink=0.85)
    ax_top.legend(loc="upper left", fontsize=8, framealpha=0.85)
    ax_top.set_title("top view (hillshade, contours in m)")
    draw_surface(ax_3d, terrain, start_m=start_m, goal_m=goal_m, ceiling_m=ceiling_m)
    ax_3d.set_title("3-D surface" + (f" (z axis up to ceiling {ceiling_m:g} m)" if ceiling_m is not None else ""))
    if title:
        fig.suptitle(title)
    return fig


def figure_png_bytes(fig, dpi: int = 130, *, palette: bool = False) -> bytes:
    """PNG bytes of a figure (closes it).

    ``palette``: quantize to 256 colours (PIL's fast octree) before writing: a hillshaded map
    compresses 4-5x smaller, and lines and text look the same at page size.
    """
    try:
        if not palette:
            buffer = io.BytesIO()
            fig.savefig(buffer, format="png", dpi=dpi)
            return buffer.getvalue()
        fig.set_dpi(dpi)
        fig.canvas.draw()
        return _palette_png(np.asarray(fig.canvas.buffer_rgba()))
    finally:
        plt.close(fig)


def _palette_png(rgba: np.ndarray) -> bytes:
    from PIL import Image  # noqa: PLC0415 (matplotlib's own imaging dependency)

    image = Image.fromarray(np.ascontiguousarray(rgba[..., :3])).quantize(256, method=Image.Quantize.FASTOCTREE)
    buffer = io.BytesIO()
    image.save(buffer, format="PNG", compress_level=6)  # 9 takes 5x longer for 2 % fewer bytes
    return buffer.getvalue()


def write_terrain_png(path: str | Path, terrain: Terrain, *, start_m=None, goal_m=None, ceiling_m=None, title: str = "") -> Path:
    """Write the terrain figure to ``path`` atomically; returns the path."""
    fig = terrain_figure(terrain, start_m=start_m, goal_m=goal_m, ceiling_m=ceiling_m, title=title)
    return write_bytes_atomic(path, figure_png_bytes(fig))


def _colour_limits(z_m: np.ndarray) -> tuple[float, float]:
    lo, hi = float(z_m.min()), float(z_m.max())
    return lo, hi if hi > lo else lo + 1.0


def _land_cmap():
    """matplotlib's "terrain" without its blue (sea) quarter: the lowest land is green, not water."""
    base = plt.get_cmap(TERRAIN_CMAP)
    return matplotlib.colors.ListedColormap(base(np.linspace(0.23, 1.0, 256)), name="terrain_land")


def _equal_xy_box(ax3d, grid: TerrainGrid) -> None:
    sx = grid.x_m[-1] - grid.x_m[0]
    sy = grid.y_m[-1] - grid.y_m[0]
    longer = max(sx, sy)
    ax3d.set_box_aspect((sx / longer, sy / longer, 0.45))
