"""Figures of the flyability report: where the path and the flight went, and where they broke a limit.

Every function takes :class:`~pipeline.flyability.checker.CheckResult` objects (``planned``, ``flown``; either
may be None) and returns a matplotlib figure; :func:`report_figures` makes all of them as PNG bytes
for :func:`pipeline.reporting.write_report`. The terrain drawing is :mod:`pipeline.plots.terrain`'s.
With ``reuse=True`` a figure's axes come from :mod:`pipeline.plots.reuse` (built once per process,
cleared of the previous report's data): every setting that depends on the data is made on every call.
"""

from __future__ import annotations

from collections.abc import Callable

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.cm import ScalarMappable
from matplotlib.colors import Normalize
from matplotlib.patches import Patch
from matplotlib.ticker import FuncFormatter, LogLocator, MaxNLocator, NullLocator

from flightworthy.protocols import Terrain
from pipeline.flyability.checker import CheckResult
from pipeline.flyability.kinds import kind as kind_of
from pipeline.flyability.kinds import kind_names
from pipeline.plots.reuse import Skeleton, agg_figure, show_colour_scale, skeleton
from pipeline.plots.terrain import draw_surface, draw_top_view, draw_wind_arrow, figure_png_bytes

PAGE_WIDTH_IN = 11.0  # figure width; at PAGE_DPI it fills the report page (max-width 1180 px) without scaling
PAGE_DPI = 100
TOP_VIEW_RESOLUTION = 220  # grid nodes along the longer side: about the top view's width in pixels
SURFACE_RESOLUTION = 32  # 3-D surface facets along the longer side (the facets dominate the 3-D drawing time)
PLANNED_STYLE = {"color": "tab:blue", "linestyle": "--", "linewidth": 1.8, "label": "planned path"}
FLOWN_STYLE = {"color": "black", "linestyle": "-", "linewidth": 1.4, "label": "flown trajectory"}
SUSTAINED_SHADE = {"color": "tab:red", "alpha": 0.22}
TRANSIENT_SHADE = {"color": "gold", "alpha": 0.35}


def _checks(planned, flown):
    return [(c, style) for c, style in ((planned, PLANNED_STYLE), (flown, FLOWN_STYLE)) if c is not None]


def _mark_violations(ax, check: CheckResult, *, three_d: bool = False) -> None:
    """Thick coloured segments over the violating samples, a marker at each interval's start.

    One line per kind and sustained-ness (segments joined with NaN breaks) and one marker line per
    kind: two calls per interval made a report with many intervals slow to draw.
    """
    dims = 3 if three_d else 2
    groups: dict[tuple[str, bool], list[np.ndarray]] = {}
    starts: dict[str, list[np.ndarray]] = {}
    for v in check.violations:
        seg = check.position_m[v.i_start : v.i_end + 1, :dims]
        groups.setdefault((v.kind, v.sustained), []).extend([seg, np.full((1, dims), np.nan)])
        starts.setdefault(v.kind, []).append(seg[0])
    for (name, sustained), parts in groups.items():
        xyz = np.vstack(parts).T
        ax.plot(*xyz, color=kind_of(name).colour, linewidth=5.0 if sustained else 3.0, alpha=0.75 if sustained else 0.5,
                solid_capstyle="round")
    for name, points in starts.items():
        ax.plot(*np.array(points).T, linestyle="none", marker=kind_of(name).marker, color=kind_of(name).colour,
                markeredgecolor="black", markersize=8)


def _violation_legend_handles(checks) -> list:
    kinds = sorted({v.kind for c, _ in checks for v in c.violations}, key=kind_names().index)
    return [
        plt.Line2D([], [], color=kind_of(k).colour, marker=kind_of(k).marker, markeredgecolor="black",
                   linewidth=4, alpha=0.8, label=f"{kind_of(k).label} violation")
        for k in kinds
    ]


def _overview_skeleton() -> Skeleton:
    # Fixed axes positions (no layout engine: constrained layout cost half of the report's drawing time).
    fig = agg_figure(PAGE_WIDTH_IN, 4.9)
    ax_top = fig.add_axes((0.07, 0.09, 0.355, 0.76))
    ax_bar = fig.add_axes((0.45, 0.15, 0.012, 0.64))  # clear of the top view's last x tick label
    ax_3d = fig.add_axes((0.58, 0.0, 0.42, 0.9), projection="3d")  # room on its left for the z label
    # the colour bar's own mappable: each report sets its colours and range (show_colour_scale)
    colorbar = fig.colorbar(ScalarMappable(norm=Normalize(0.0, 1.0)), cax=ax_bar, label="terrain height (m)")
    return Skeleton(fig, (ax_top, ax_bar, ax_3d), (ax_top, ax_3d), colorbar)


def overview_figure(terrain: Terrain, *, planned=None, flown=None, start_m=None, goal_m=None, ceiling_m=None, title="",
                    wind=None, reuse: bool = False):
    """Top view (left) and 3-D view (right) of the terrain with the planned path and the flight.

    ``wind`` is ``(speed_mps, from_rad, turbulence)`` or None: an arrow in the top view where there is wind.
    """
    checks = _checks(planned, flown)
    sk = skeleton("report overview", _overview_skeleton, reuse=reuse)
    fig, (ax_top, _, ax_3d) = sk.figure, sk.axes
    mappable = draw_top_view(ax_top, terrain, start_m=start_m, goal_m=goal_m, resolution=TOP_VIEW_RESOLUTION,
                             contour_labels=False)  # the colour bar gives the heights; labels cost a fifth of the figure
    show_colour_scale(sk.colorbar, mappable)
    sk.colorbar.locator = MaxNLocator(5)
    for check, style in checks:
        ax_top.plot(check.position_m[:, 0], check.position_m[:, 1], **style)
        _mark_violations(ax_top, check)
    _include_tracks(ax_top, terrain, checks)
    if wind is not None:
        draw_wind_arrow(ax_top, *wind)
    handles, _ = ax_top.get_legend_handles_labels()
    handles += _violation_legend_handles(checks)  # above the panels: on the map a legend hides the path
    fig.legend(handles=handles, loc="upper left", bbox_to_anchor=(0.01, 0.995), ncol=(len(handles) + 1) // 2, fontsize=8,
               frameon=False)
    draw_surface(ax_3d, terrain, start_m=start_m, goal_m=goal_m, ceiling_m=_z_top(checks, ceiling_m),
                 resolution=SURFACE_RESOLUTION)
    for check, style in checks:
        ax_3d.plot(check.position_m[:, 0], check.position_m[:, 1], check.position_m[:, 2], **style)
        _mark_violations(ax_3d, check, three_d=True)
    ax_3d.set_title("3-D view", fontsize=9, y=0.9)
    # Fewer ticks: creating tick objects was 40 % of this figure's drawing time.
    for axis in (ax_3d.xaxis, ax_3d.yaxis, ax_3d.zaxis):
        axis.set_major_locator(MaxNLocator(4))
    ax_top.locator_params(nbins=5)
    ax_3d.view_init(elev=28, azim=-125)
    ax_3d.grid(False)  # the 3-D grid lines were a quarter of the view's drawing; the ticks stay
    if title:
        fig.suptitle(title)
    return fig


def _include_tracks(ax, terrain: Terrain, checks) -> None:
    """Widen the top view beyond the map when a path or flight leaves it (that is worth seeing)."""
    (x0, x1), (y0, y1) = terrain.x_bounds_m, terrain.y_bounds_m
    xs = np.concatenate([[x0, x1]] + [c.position_m[:, 0] for c, _ in checks])
    ys = np.concatenate([[y0, y1]] + [c.position_m[:, 1] for c, _ in checks])
    if xs.min() < x0 or xs.max() > x1 or ys.min() < y0 or ys.max() > y1:
        pad = 0.02 * max(xs.max() - xs.min(), ys.max() - ys.min())
        ax.set_xlim(xs.min() - pad, xs.max() + pad)
        ax.set_ylim(ys.min() - pad, ys.max() + pad)
        ax.add_patch(plt.Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, edgecolor="grey", linewidth=1.0,
                                   linestyle="-", label="map boundary"))


def _z_top(checks, ceiling_m):
    # Scale the 3-D box to what was flown (with headroom), not to a far-away airspace ceiling.
    highest = max((float(np.max(c.position_m[:, 2])) for c, _ in checks), default=None)
    if highest is None:
        return ceiling_m
    top = 1.15 * highest
    return min(top, ceiling_m) if ceiling_m is not None else top


def _one_axes_skeleton(height_in: float, **margins) -> Callable[[], Skeleton]:
    def build() -> Skeleton:
        fig = agg_figure(PAGE_WIDTH_IN, height_in)
        ax = fig.subplots()
        fig.subplots_adjust(**margins)
        return Skeleton(fig, (ax,), (ax,))
    return build


def altitude_profile_figure(*, planned=None, flown=None, title="", reuse: bool = False):
    """Altitude along the track with the terrain under it and the clearance floor."""
    checks = _checks(planned, flown)
    sk = skeleton("report altitude", _one_axes_skeleton(3.6, left=0.07, right=0.985, bottom=0.13, top=0.84), reuse=reuse)
    fig, (ax,) = sk.figure, sk.axes
    ground_check = flown if flown is not None else planned
    unit, per_m = _distance_unit(checks)
    longest_m = max(float(c.along_track_m[-1]) for c, _ in checks)
    s = ground_check.along_track_m * per_m
    floor = ground_check.limits.min_clearance_m
    base = min(0.0, float(np.min(ground_check.terrain_m)))
    ax.fill_between(s, base, ground_check.terrain_m, color="saddlebrown", alpha=0.45,
                    label=f"terrain under the {ground_check.source} track")
    if floor > 0:
        ax.plot(s, ground_check.terrain_m + floor, color="saddlebrown", linestyle=":", linewidth=1.5,
                label=f"clearance floor (terrain + {floor:g} m)")
    if flown is not None and planned is not None:
        ax.plot(planned.along_track_m * per_m, planned.terrain_m, color="tab:blue", linewidth=0.8, alpha=0.6,
                label="terrain under the planned path")
    for check, style in checks:
        ax.plot(check.along_track_m * per_m, check.position_m[:, 2], **style)
        for v in check.violations:
            if kind_of(v.kind).on_altitude_profile:
                seg = slice(v.i_start, v.i_end + 1)
                ax.plot(check.along_track_m[seg] * per_m, check.position_m[seg, 2], color=kind_of(v.kind).colour,
                        linewidth=5 if v.sustained else 3, alpha=0.7)
    handles, _ = ax.get_legend_handles_labels()
    handles += _violation_legend_handles([(c, s) for c, s in checks if any(kind_of(v.kind).on_altitude_profile for v in c.violations)])
    ax.legend(handles=handles, loc="lower left", bbox_to_anchor=(0.0, 1.0), ncol=min(len(handles), 4), fontsize=8,
              frameon=False)  # above the axes: "best" costs a search over every vertex and may still cover a line
    ax.set_xlabel(f"distance along track ({unit})")
    ax.set_ylabel("altitude z (m)")
    ax.set_xlim(0, longest_m * per_m)
    ax.set_ylim(bottom=base)
    ax.locator_params(axis="y", nbins=5)
    ax.grid(alpha=0.3)
    ax.set_title(title, fontsize=10, y=1.0)  # also when empty: a reused axes may hold the last one
    return fig


def _limit_label(name: str, values: np.ndarray, unit: str, spec: str) -> str:
    """``max climb 6.2 deg``, or ``max climb 4.6-6.2 deg at the altitudes flown`` when it varies."""
    low, high = f"{float(np.min(values)):{spec}}", f"{float(np.max(values)):{spec}}"
    if low == high:  # equal as shown ("11.8-11.8 deg" says nothing)
        return f"{name} {high} {unit}"
    return f"{name} {low}-{high} {unit} at the altitudes flown"


def _shade(ax, check: CheckResult, kinds: tuple[str, ...], per_m: float, band: tuple[float, float] = (0.0, 1.0)) -> None:
    """Shade the check's violations of ``kinds`` over their along-track span (x in ``per_m`` units),
    over the axes' height fraction ``band``."""
    s = check.along_track_m * per_m
    # A one-sample interval has zero width: widen it by half a sample step each side so it shows.
    half = 0.5 * float(np.median(np.diff(s))) if len(s) > 1 else 0.0
    for v in check.violations:
        if v.kind in kinds:
            ax.axvspan(s[v.i_start] - half, s[v.i_end] + half, ymin=band[0], ymax=band[1],
                       **(SUSTAINED_SHADE if v.sustained else TRANSIENT_SHADE), linewidth=0)


_SUPERSCRIPT = str.maketrans("-0123456789", "\u207b\u2070\u00b9\u00b2\u00b3\u2074\u2075\u2076\u2077\u2078\u2079")


def _power_of_ten_label(value: float, _pos=None) -> str:
    """``3×10⁻⁴`` (``10⁻³`` for a power of ten) in plain Unicode text: the same label as
    matplotlib's scientific log formatter without parsing mathtext for each tick."""
    if not np.isfinite(value) or value <= 0:
        return ""
    exponent = int(np.floor(np.log10(value) + 1e-9))
    mantissa = value / 10.0**exponent
    power = "10" + str(exponent).translate(_SUPERSCRIPT)
    return power if abs(mantissa - 1.0) < 1e-6 else f"{mantissa:.0f}\u00d7{power}"


def _distance_unit(checks) -> tuple[str, float]:
    """km for km-scale tracks, else m: ``(unit, factor from metres)``."""
    longest_m = max(float(c.along_track_m[-1]) for c, _ in checks)
    return ("km", 1e-3) if longest_m >= 2000.0 else ("m", 1.0)


def _limits_skeleton() -> Skeleton:
    fig = agg_figure(PAGE_WIDTH_IN, 5.6)
    axes = tuple(fig.subplots(2, 1, sharex=True))
    fig.subplots_adjust(left=0.085, right=0.985, bottom=0.09, top=0.87, hspace=0.28)
    return Skeleton(fig, axes, axes)


def limits_figure(*, planned=None, flown=None, title="", reuse: bool = False):
    """Curvature (top) and flight-path angle (bottom) along the track: the planned path and the
    flight on the same axes, the limits at each sample's altitude, violations shaded.

    Along the track (not against time) so that plan and flight line up. The flight's violations
    shade the whole height, the plan's a band at the bottom (the whole height when nothing was
    flown). Limit values are in the titles; one legend above the panels explains the lines.
    """
    checks = _checks(planned, flown)
    unit, per_m = _distance_unit(checks)
    sk = skeleton("report limits", _limits_skeleton, reuse=reuse)
    fig, (ax_k, ax_g) = sk.figure, sk.axes
    for check, style in checks:
        s = check.along_track_m * per_m
        band = (0.0, 0.06) if check.source == "planned" and flown is not None else (0.0, 1.0)
        kappa = np.where(np.isfinite(check.curvature_per_m), check.curvature_per_m, np.nan)
        ax_k.plot(s, kappa, color=style["color"], linestyle=style["linestyle"], linewidth=1.2)
        ax_g.plot(s, np.degrees(check.climb_rad), color=style["color"], linestyle=style["linestyle"], linewidth=1.2)
        _shade(ax_k, check, ("curvature",), per_m, band)
        _shade(ax_g, check, ("climb", "descent"), per_m, band)
    judged = flown if flown is not None else planned  # the limits at the altitudes of what is judged
    s = judged.along_track_m * per_m
    z = judged.position_m[:, 2]
    kappa_limit = judged.limits.at_altitudes("max_curvature_per_m", z)
    climb_deg = np.degrees(judged.limits.at_altitudes("max_climb_rad", z))
    descent_deg = np.degrees(judged.limits.at_altitudes("max_descent_rad", z))
    ax_k.plot(s, kappa_limit, color="tab:red", linestyle=":", linewidth=1.4)
    ax_g.plot(s, climb_deg, color="tab:orange", linestyle=":", linewidth=1.4)
    ax_g.plot(s, -descent_deg, color="tab:purple", linestyle=":", linewidth=1.4)
    curvature_all = np.concatenate([c.curvature_per_m for c, _ in checks])
    positive = curvature_all[np.isfinite(curvature_all) & (curvature_all > 0)]
    if positive.size and judged.limits.max_curvature_per_m / max(positive.min(), 1e-12) > 30:
        ax_k.set_yscale("log")
        decades = np.log10(max(float(np.max(positive)), judged.limits.max_curvature_per_m) / positive.min())
        # labels at 1 and 3 x 10^k; over many decades at every few 10^k (given subs, LogLocator gives
        # no tick at all when it has to skip decades) ...
        ax_k.yaxis.set_major_locator(LogLocator(subs=(1.0, 3.0), numticks=20) if decades <= 6
                                     else LogLocator(subs=(1.0,), numticks=8))
        ax_k.yaxis.set_major_formatter(FuncFormatter(_power_of_ten_label))  # plain text: mathtext was 10 % of the drawing
        ax_k.yaxis.set_minor_locator(NullLocator())  # ... and no minor ticks: most of a log axis's drawing cost
    methods = ", ".join(f"{c.source} {c.derivative_method}" for c, _ in checks)
    # y given: matplotlib then skips measuring the tick labels to place the title
    ax_k.set_title(f"curvature ({methods}); limit {_limit_label('turn radius >=', 1.0 / kappa_limit, 'm', '.0f')}",
                   fontsize=9, y=1.0)
    ax_g.set_title(f"flight-path angle; {_limit_label('max climb', climb_deg, 'deg', '.1f')}, "
                   f"{_limit_label('max descent', descent_deg, 'deg', '.1f')}", fontsize=9, y=1.0)
    ax_k.set_ylabel("curvature (1/m)")
    ax_g.set_ylabel("flight-path angle (deg)")
    ax_g.set_xlabel(f"distance along track ({unit}); the planned path's violations: band at the bottom"
                    if planned is not None and flown is not None else f"distance along track ({unit})")
    ax_g.locator_params(axis="y", nbins=5)
    ax_g.set_xlim(0, max(float(c.along_track_m[-1]) for c, _ in checks) * per_m)
    for ax in (ax_k, ax_g):
        ax.grid(alpha=0.3)
    handles = [plt.Line2D([], [], **style) for _, style in checks]
    handles += [plt.Line2D([], [], color=c, linestyle=":", linewidth=1.4, label=label) for c, label in (
        ("tab:red", "max curvature"), ("tab:orange", "max climb"), ("tab:purple", "max descent"))]
    handles += [Patch(**SUSTAINED_SHADE, label="sustained violation"), Patch(**TRANSIENT_SHADE, label="transient exceedance")]
    fig.legend(handles=handles, loc="upper center", ncol=len(handles), fontsize=8, frameon=False)
    if title:
        fig.suptitle(title)
    return fig


def cross_track_figure(t_s, series_m: dict, *, title="", reuse: bool = False):
    """Tracking error of the flight against time: one line per series (3-D distance, lateral, vertical)."""
    t = np.asarray(t_s, float)
    colours = {"cross_track_m": "black", "lateral_cross_track_m": "tab:blue", "vertical_cross_track_m": "tab:orange"}
    names = {"cross_track_m": "3-D distance to the path", "lateral_cross_track_m": "lateral (signed)",
             "vertical_cross_track_m": "vertical (signed)"}
    sk = skeleton("report cross-track", _one_axes_skeleton(3.2, left=0.07, right=0.985, bottom=0.15, top=0.86), reuse=reuse)
    fig, (ax,) = sk.figure, sk.axes
    for key, values in series_m.items():
        e = np.asarray(values, float)
        rms = float(np.sqrt(np.mean(e**2)))
        ax.plot(t, e, color=colours.get(key, None), linewidth=1.0 if key == "cross_track_m" else 0.9,
                label=f"{names.get(key, key)}: RMS {rms:.2f} m, max |e| {np.max(np.abs(e)):.2f} m")
    ax.axhline(0.0, color="grey", linewidth=0.6)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("tracking error (m)")
    ax.set_xlim(t[0], t[-1])
    ax.locator_params(axis="y", nbins=5)
    ax.grid(alpha=0.3)
    ax.legend(loc="lower left", bbox_to_anchor=(0.0, 1.0), ncol=len(series_m), fontsize=8, frameon=False)
    ax.set_title(title, fontsize=10, y=1.0)
    return fig


def report_figures(terrain: Terrain, *, planned=None, flown=None, cross_track=None, start_m=None, goal_m=None,
                   ceiling_m=None, wind=None, dpi: int = PAGE_DPI, reuse: bool = True) -> dict[str, bytes]:
    """All figures of a report as ``{caption: PNG bytes}``, in reading order.

    ``cross_track`` is ``(t_s, {column name: errors})`` of the flight, if known; ``wind`` as in
    :func:`overview_figure`. Each figure is drawn once at the page's width and written as a
    256-colour PNG (docs/performance.md, "Jobs and reports"); ``reuse``: on the axes of the
    process's previous report (:mod:`pipeline.plots.reuse`), the same picture as on new ones.
    """
    makers = {
        "Terrain with the planned path and the flown trajectory (violations marked)": lambda: overview_figure(
            terrain, planned=planned, flown=flown, start_m=start_m, goal_m=goal_m, ceiling_m=ceiling_m, wind=wind,
            reuse=reuse),
        "Altitude along the track": lambda: altitude_profile_figure(planned=planned, flown=flown, reuse=reuse),
        "Curvature and flight-path angle along the track": lambda: limits_figure(planned=planned, flown=flown,
                                                                                  reuse=reuse),
    }
    if cross_track is not None:
        makers["Cross-track error"] = lambda: cross_track_figure(*cross_track, reuse=reuse)
    return {caption: figure_png_bytes(make(), dpi=dpi, palette=True) for caption, make in makers.items()}
